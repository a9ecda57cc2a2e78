"""``bench validate``: every registered optimiser on test problems with known fronts.

The runs go through the experiments' machinery (cells, the per-run executor, local worker
processes) under the named :data:`REFERENCE_PROTOCOL` (that of
docs/reference-values.md): ``budget`` evaluations, ``pop_size`` individuals (and
archive), pymoo seeds 1..``seeds``, hypervolume (moocore, exact) of the reported front in the
objectives' own scale against the reference point (1.1, …, 1.1), points that do not dominate
it counted as nothing. Reported per algorithm and problem: median and IQR. Nothing is stored.

``normalise="front"`` divides the reported front by the analytic front's range first (its ideal
and nadir, from the problem's ``pareto_front()``), the normalisation jMetal's studies use: the
SMPSO validation of docs/optimisers.md, whose jMetalPy figures are :data:`JMETALPY_SMPSO`.
Both keep the reference point 1.1 on purpose: they are compared with figures published under
that protocol, not with the reports' COCO-normalised ``hv``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis.indicators import hypervolume
from ..experiments.campaign import execute_cells
from ..experiments.cells import Cell, plan
from ..experiments.config import Experiment
from ..store import RunResult

#: how the reported front is scaled before its hypervolume is taken
NORMALISATIONS = ("none", "front")

#: jMetalPy 1.10.0's SMPSO under the SMPSO validation's settings (swarm and leader archive 100,
#: 25,000 evaluations, seeds 1..5, ``normalise="front"``): problem -> hypervolumes of seeds 1..5,
#: measured with ``python examples/jmetalpy_smpso.py`` (docs/optimisers.md)
JMETALPY_SMPSO: dict[str, tuple[float, ...]] = {
    "zdt1": (0.8719, 0.8720, 0.8718, 0.8718, 0.8719),
    "zdt4": (0.8717, 0.8714, 0.8715, 0.8714, 0.8716),
    "dtlz1": (1.0789, 1.0346, 1.0575, 1.0699, 0.6706),
    "dtlz2": (0.6696, 0.6766, 0.6664, 0.6757, 0.6831),
}

DEFAULT_PROBLEMS = ("zdt1", "zdt2", "zdt4", "zdt6", "dtlz1", "dtlz2", "dtlz3", "dtlz4")
#: entries with this tag are too large for the protocol's 25,000 evaluations
SKIP_TAG = "paper-scale"


def default_algorithms() -> list[str]:
    """Every registered algorithm (plug-ins included) not tagged ``paper-scale`` or
    ``needs-graph`` (ZDT/DTLZ offer no CasADi graph for ipopt-ms)."""
    from algorithms.gradient.entries import NEEDS_GRAPH

    from .. import plugins

    skip = {SKIP_TAG, NEEDS_GRAPH}
    return [n for n, e in plugins.entries("algorithms").items() if not skip & e.tags]


def front_hypervolume(
    f: np.ndarray | None, ref: float = 1.1, scale: tuple[np.ndarray, np.ndarray] | None = None
) -> float:
    """HV of ``f`` (n, m) against (ref, …, ref), after mapping ``scale`` = (ideal, nadir),
    each (m,), to 0 and 1 when given; points not dominating it are ignored; 0 for no front."""
    if f is None or len(f) == 0:
        return 0.0
    f = np.atleast_2d(f)
    if scale is not None:
        ideal, nadir = scale
        f = (f - ideal) / (nadir - ideal)
    return hypervolume(f, np.full(f.shape[1], ref))


def front_scale(problem: str) -> tuple[np.ndarray, np.ndarray]:
    """(ideal, nadir) of ``problem``'s analytic front; ``ValueError`` naming the problem when it
    has none (or a degenerate one) to normalise by."""
    import problems

    front = problems.get_problem(problem).pareto_front()
    if front is None or not len(front):
        raise ValueError(
            f"problem {problem!r} has no analytic front to normalise by; use normalise='none' "
            "or a problem with a known front (ZDT, DTLZ, WFG, ...)"
        )
    front = np.atleast_2d(np.asarray(front, dtype=float))
    ideal, nadir = front.min(axis=0), front.max(axis=0)
    if not (nadir > ideal).all():
        raise ValueError(f"problem {problem!r}: its analytic front is flat in some objective")
    return ideal, nadir


@dataclass(frozen=True)
class Protocol:
    """The reference protocol of docs/reference-values.md: ``budget`` evaluations,
    ``pop_size`` individuals (and archive), pymoo seeds 1..``seeds`` (the raw integers, not
    the experiments' seed sequence, so that figures compare with the published ones), the
    hypervolume of the front the algorithm *reports* (not the run's archive) in the
    objectives' own scale at (``ref``, …, ``ref``)."""

    budget: int = 25_000
    pop_size: int = 100
    seeds: int = 10
    ref: float = 1.1
    normalise: str = "none"

    def __post_init__(self) -> None:
        if self.normalise not in NORMALISATIONS:
            raise ValueError(
                f"normalise={self.normalise!r} is not one of {', '.join(NORMALISATIONS)}"
            )


REFERENCE_PROTOCOL = Protocol()


def published_rows(
    algorithm_names: Sequence[str], problem_names: Sequence[str], normalise: str
) -> dict[str, dict[str, tuple[float, ...]]]:
    """The published figures that belong beside a validation table: jMetalPy's SMPSO when
    ``smpso`` is validated with ``normalise="front"`` on a problem it was measured on."""
    if normalise != "front" or "smpso" not in algorithm_names:
        return {}
    row = {p: JMETALPY_SMPSO[p] for p in problem_names if p in JMETALPY_SMPSO}
    return {"jMetalPy 1.10.0 SMPSO": row} if row else {}


def protocol_cells(
    algorithm_names: Sequence[str], problem_names: Sequence[str], protocol: Protocol
) -> list[Cell]:
    """The runs of the protocol as runner cells: the experiments' machinery, except that
    pymoo gets seed i itself for seed index i."""
    exp = Experiment(
        name="validate",
        problems=list(problem_names),
        algorithms=list(algorithm_names),
        seed_list=list(range(1, protocol.seeds + 1)),
        budget=protocol.budget,
        pop=protocol.pop_size,
        checkpoints=1,
    )
    cells = plan(exp)
    return [Cell(c.key, dataclasses.replace(c.config, run_seed=c.config.seed_index)) for c in cells]


def validate(
    algorithm_names: Sequence[str],
    problem_names: Sequence[str] = DEFAULT_PROBLEMS,
    seeds: int = 10,
    budget: int = 25_000,
    pop_size: int = 100,
    jobs: int = 1,
    progress: Callable[[str], None] | None = None,
    normalise: str = "none",
) -> dict[tuple[str, str], list[float]]:
    """Hypervolumes per (algorithm, problem), one per seed (1..seeds), in seed order; a run
    that raises gets NaN (its traceback goes to ``progress``). ``normalise`` is one of
    :data:`NORMALISATIONS` (a problem without an analytic front raises ``ValueError`` under
    ``"front"`` before anything runs)."""
    protocol = Protocol(budget=budget, pop_size=pop_size, seeds=seeds, normalise=normalise)
    scales = {p: front_scale(p) for p in problem_names} if normalise == "front" else {}
    cells = protocol_cells(algorithm_names, problem_names, protocol)
    results: dict[tuple[str, str], dict[int, float]] = {}
    count = iter(range(1, len(cells) + 1))

    def collect(cell: Cell, result: RunResult) -> None:
        cfg = cell.config
        ok = result.status == "ok"
        scale = scales.get(cfg.problem.name)
        hv = front_hypervolume(result.reported_f, protocol.ref, scale) if ok else float("nan")
        results.setdefault((cfg.algorithm.name, cfg.problem.name), {})[cfg.seed_index] = hv
        if progress:
            secs = result.timings.get("wall_seconds", 0.0)
            progress(
                f"[{next(count)}/{len(cells)}] {cfg.algorithm.name} {cfg.problem.name} seed "
                f"{cfg.seed_index}: HV {hv:.6f} ({secs:.1f} s)"
            )
            if result.error:
                progress(result.error)

    execute_cells(cells, jobs=jobs, on_result=collect)
    return {k: [v[s] for s in sorted(v)] for k, v in results.items()}


def markdown_table(
    results: dict[tuple[str, str], list[float]],
    problem_names: Sequence[str],
    published: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
) -> str:
    """Rows = algorithms (sorted), then the ``published`` rows (label -> problem -> values, in
    their order), columns = problems, cells = 'median (IQR)'."""
    results = dict(results)
    for label, values in (published or {}).items():
        for p, v in values.items():
            results[(label, p)] = list(v)
    algs = sorted({a for a, _ in results} - set(published or {})) + list(published or {})
    head = "| algorithm | " + " | ".join(problem_names) + " |"
    sep = "|---|" + "---|" * len(problem_names)
    rows = [head, sep]
    for a in algs:
        cells = []
        for p in problem_names:
            hv = results.get((a, p))
            if not hv:
                cells.append("–")
                continue
            ok = [v for v in hv if not np.isnan(v)]
            if not ok:
                cells.append("failed")
                continue
            q1, med, q3 = np.percentile(ok, [25, 50, 75])
            note = f", {len(hv) - len(ok)} failed" if len(ok) < len(hv) else ""
            cells.append(f"{med:.4f} ({q3 - q1:.1e}{note})")
        rows.append(f"| {a} | " + " | ".join(cells) + " |")
    return "\n".join(rows)
