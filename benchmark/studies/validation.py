"""``bench validate``: every registered optimiser on test problems with known fronts.

The runs go through the experiments' machinery (cells, the per-run executor, local worker
processes) under the named :data:`REFERENCE_PROTOCOL` (that of
docs/reference-values.md): ``budget`` evaluations, ``pop_size`` individuals (and
archive), pymoo seeds 1..``seeds``, hypervolume (moocore, exact) of the reported front in the
objectives' own scale against the reference point (1.1, …, 1.1), points that do not dominate
it counted as nothing. Reported per algorithm and problem: median and IQR. Nothing is stored.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..analysis.indicators import hypervolume
from ..experiments.campaign import execute_cells
from ..experiments.cells import Cell, plan
from ..experiments.config import Experiment
from ..store import RunResult

DEFAULT_PROBLEMS = ("zdt1", "zdt2", "zdt4", "zdt6", "dtlz1", "dtlz2", "dtlz3", "dtlz4")
#: entries with this tag are too large for the protocol's 25,000 evaluations
SKIP_TAG = "paper-scale"


def default_algorithms() -> list[str]:
    """Every registered algorithm (plug-ins included) not tagged ``paper-scale``."""
    from .. import plugins

    return [n for n, e in plugins.entries("algorithms").items() if SKIP_TAG not in e.tags]


def front_hypervolume(f: np.ndarray | None, ref: float = 1.1) -> float:
    """HV of ``f`` (n, m) against (ref, …, ref); points not dominating it are ignored; 0
    for no front."""
    if f is None or len(f) == 0:
        return 0.0
    f = np.atleast_2d(f)
    return hypervolume(f, np.full(f.shape[1], ref))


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


REFERENCE_PROTOCOL = Protocol()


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
) -> dict[tuple[str, str], list[float]]:
    """Hypervolumes per (algorithm, problem), one per seed (1..seeds), in seed order; a run
    that raises gets NaN (its traceback goes to ``progress``)."""
    protocol = Protocol(budget=budget, pop_size=pop_size, seeds=seeds)
    cells = protocol_cells(algorithm_names, problem_names, protocol)
    results: dict[tuple[str, str], dict[int, float]] = {}
    count = iter(range(1, len(cells) + 1))

    def collect(cell: Cell, result: RunResult) -> None:
        cfg = cell.config
        ok = result.status == "ok"
        hv = front_hypervolume(result.reported_f, protocol.ref) if ok else float("nan")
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
    results: dict[tuple[str, str], list[float]], problem_names: Sequence[str]
) -> str:
    """Rows = algorithms, columns = problems, cells = 'median (IQR)'."""
    algs = sorted({a for a, _ in results})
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
