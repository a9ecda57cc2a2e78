"""``bench overhead``: the optimisers' own time against the evaluations, per generation.

Any registered algorithm (built-ins and plug-ins), :func:`measure_algorithms`: one run per
algorithm exactly as a campaign's cell runs it (the same configuration, the same
:func:`~benchmark.experiments.runner.run_algorithm`), its wall time split per generation (one
``evaluate`` call) into the evaluation, the harness (the run's archive, its snapshots, the
wrapper's pymoo interface) and the algorithm (everything else: its own arithmetic and pymoo's
object model around it), plus the problem's set-up and the store's write of the result (into a
temporary store, with the real store code). Either the registry's implementation or the
reference pymoo flow it reproduces, or both side by side. Our own studies of the harness (the
mopso-paper report, pymoo's loop against a campaign's cell) are in the checkout's
``studies/overhead.py``.
"""

from __future__ import annotations

import itertools
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import algorithms

from .. import plugins
from ..experiments.cells import Cell, plan
from ..experiments.config import Experiment
from ..experiments.options import DEFAULT_BUDGET, ExperimentOptions
from ..experiments.runner import (
    build_algorithm,
    build_problem,
    prepare_algorithm,
    run_algorithm,
    run_result,
)
from ..store import RunConfig, RunStore

#: ``bench overhead``'s defaults: problem, population, budget, seed index
DEFAULT_PROBLEM = "paper"
DEFAULT_POP = 100
#: the experiments' default number of archive snapshots per run
DEFAULT_CHECKPOINTS: int = ExperimentOptions.checkpoints
IMPLEMENTATIONS = ("default", "reference", "both")


@dataclass(frozen=True)
class AlgorithmOverhead:
    """One run of one algorithm, its time split (seconds unless the name says ms).

    ``wall_seconds`` is pymoo's ``minimize`` = ``evaluation_seconds`` + ``harness_seconds``
    + ``algorithm_seconds``; ``setup_seconds`` (building the problem and the algorithm) and
    ``store_seconds`` (writing the run's record into a store) come before and after it.
    ``per_generation`` holds (evaluation, harness, algorithm) seconds of each generation,
    (generations, 3): a generation runs from the start of one ``evaluate`` call to the start
    of the next (the last one to the end of the run), so the algorithm's set-up before the
    first call is in the totals only. ``implementation`` is the factory used (``default``
    or ``reference``); ``kind`` is what the algorithm says it is (its ``implementation``
    attribute: ``native`` for an array-native class, ``pymoo`` when it says nothing).
    """

    algorithm: str
    implementation: str
    kind: str
    problem: str
    pop_size: int
    budget: int
    evaluations: int
    setup_seconds: float
    wall_seconds: float
    evaluation_seconds: float
    harness_seconds: float
    algorithm_seconds: float
    store_seconds: float
    per_generation: np.ndarray

    @property
    def generations(self) -> int:
        return len(self.per_generation)

    @property
    def own_seconds(self) -> float:
        """The optimiser's own time: harness and algorithm."""
        return self.harness_seconds + self.algorithm_seconds

    @property
    def own_per_evaluation(self) -> float:
        """Own time over evaluation time (inf when the evaluations took no measurable time)."""
        return self.own_seconds / self.evaluation_seconds if self.evaluation_seconds else np.inf

    def median_ms(self) -> tuple[float, float, float]:
        """Median ms per generation of the evaluation, the harness and the algorithm."""
        med = np.median(self.per_generation, axis=0) * 1e3
        return float(med[0]), float(med[1]), float(med[2])


def algorithm_names(spec: str) -> list[str]:
    """``"a,b"`` -> ``["a", "b"]``; ``"all"`` -> every registered algorithm not tagged
    ``paper-scale`` (plug-ins included). An unknown name raises the registry's
    ``ValueError``, which lists the valid ones."""
    if spec.strip() == "all":
        plugins.load_entry_points()
        return [n for n in algorithms.names() if "paper-scale" not in algorithms.describe(n).tags]
    names = [n.strip() for n in spec.split(",") if n.strip()]
    if not names:
        raise ValueError(f"--algo {spec!r} names no algorithm; give NAME[,NAME...] or all")
    for name in names:
        plugins.resolve("algorithms", name)
    return names


def measure_algorithms(
    names: Sequence[str],
    problem: str = DEFAULT_PROBLEM,
    *,
    pop: int | None = None,
    budget: int = DEFAULT_BUDGET,
    seed: int = 0,
    checkpoints: int = DEFAULT_CHECKPOINTS,
    implementation: str = "default",
    repeats: int = 1,
    warm_up: bool = True,
    progress: Callable[[str], None] | None = None,
) -> list[AlgorithmOverhead]:
    """One run per algorithm and implementation (``default``, ``reference`` or ``both``,
    the two measured one after the other for each algorithm), in this process.

    Each run is the first cell of a campaign of that algorithm on ``problem`` (seed index
    ``seed``, ``budget`` evaluations, ``checkpoints`` snapshots), with ``pop_size`` set to
    ``pop``; without ``pop``, 100, or the entry's own default for one tagged ``paper-scale``
    (a paper-scale entry differs from its base entry by its population). ``warm_up`` runs
    each first for two generations, unmeasured, so that the rows do not depend on their
    order (the first run in a process pays for imports and first calls of everything it
    uses); the problem's one-time compilation is then outside the rows too (``bench perf``
    reports it). With ``repeats``, each is run that many times (the implementations
    alternately) and the run with the shortest wall time is kept, as ``bench perf`` keeps
    its best."""
    if implementation not in IMPLEMENTATIONS:
        raise ValueError(
            f"implementation {implementation!r} is not one of {', '.join(IMPLEMENTATIONS)}"
        )
    kinds = ("default", "reference") if implementation == "both" else (implementation,)
    rows: list[AlgorithmOverhead] = []
    with tempfile.TemporaryDirectory(prefix="trajbench-overhead-") as tmp:

        def cell_of(name: str, size: int, evaluations: int) -> Cell:
            exp = Experiment(
                name="overhead",
                out=Path(tmp),
                problems=[problem],
                algorithms=[(name, {"pop_size": size})],
                seed_list=[seed],
                budget=evaluations,
                checkpoints=checkpoints,
            )
            return plan(exp)[0]

        def store() -> RunStore:
            runs = RunStore(Path(tmp) / f"store-{next(count)}")
            runs.ensure_writable()
            return runs

        count = itertools.count()
        for name in names:
            entry = plugins.resolve("algorithms", name)
            size = pop if pop is not None else default_pop(entry.tags, entry.options)
            cell = cell_of(name, size, budget)
            if warm_up:  # what a process does once (imports, first calls) is not the row's
                short = cell_of(name, size, min(budget, 2 * size))
                for kind in kinds:
                    _measure_cell(short.key, short.config, name, kind, store())
            runs: dict[str, list[AlgorithmOverhead]] = {kind: [] for kind in kinds}
            for i in range(repeats):  # alternately, so that both see the same machine
                for kind in kinds:
                    if progress:
                        progress(
                            f"overhead: {name} ({kind}) on {problem}, {budget} evaluations"
                            + (f", run {i + 1} of {repeats}" if repeats > 1 else "")
                        )
                    runs[kind].append(_measure_cell(cell.key, cell.config, name, kind, store()))
            rows.extend(min(runs[kind], key=lambda r: r.wall_seconds) for kind in kinds)
    return rows


def default_pop(tags: frozenset[str], options: Mapping[str, Any]) -> int:
    """100, or a paper-scale entry's own population (that is what makes it paper-scale)."""
    return int(options["pop_size"]) if "paper-scale" in tags else DEFAULT_POP


def _measure_cell(
    key: str, config: RunConfig, name: str, kind: str, store: RunStore
) -> AlgorithmOverhead:
    started = time.time()
    t0 = time.perf_counter()
    problem = build_problem(config)
    alg = build_algorithm(config, reference=kind == "reference")
    prepare_algorithm(alg, problem)
    t1 = time.perf_counter()
    wrapped, res = run_algorithm(problem, alg, config.budget, config.run_seed, config.checkpoints)
    t2 = time.perf_counter()
    result = run_result(
        key, config, wrapped, res, setup_seconds=t1 - t0, run_seconds=t2 - t1, started=started
    )
    store.write(result)
    t3 = time.perf_counter()
    starts = np.array([b[0] for b in wrapped.batches])
    evaluation = np.array([b[1] for b in wrapped.batches])
    harness = np.asarray(wrapped.harness, dtype=float)
    spans = np.diff(np.r_[starts, t2])
    per_generation = np.column_stack([evaluation, harness, spans - evaluation - harness])
    timings = result.timings
    return AlgorithmOverhead(
        algorithm=name,
        implementation=kind,
        kind=str(result.details["implementation"]),
        problem=config.problem.name,
        pop_size=int(config.algorithm.resolved["pop_size"]),
        budget=config.budget,
        evaluations=wrapped.n_eval,
        setup_seconds=timings["setup_seconds"],
        wall_seconds=t2 - t1,
        evaluation_seconds=timings["evaluation_seconds"],
        harness_seconds=timings["harness_seconds"],
        algorithm_seconds=timings["algorithm_seconds"],
        store_seconds=t3 - t2,
        per_generation=per_generation,
    )


#: the table's columns: header, and the cell of a row
_COLUMNS: tuple[tuple[str, Callable[[AlgorithmOverhead], str]], ...] = (
    ("algorithm", lambda r: r.algorithm),
    ("implementation", lambda r: f"{r.implementation} ({r.kind})"),
    ("wall s", lambda r: f"{r.wall_seconds:.2f}"),
    ("evaluation s", lambda r: f"{r.evaluation_seconds:.2f}"),
    ("harness s", lambda r: f"{r.harness_seconds:.3f}"),
    ("algorithm s", lambda r: f"{r.algorithm_seconds:.2f}"),
    ("own/evaluation", lambda r: f"{r.own_per_evaluation:.2f}"),
    ("generations", lambda r: str(r.generations)),
    ("ms/gen eval·harness·alg", lambda r: "{:.2f} · {:.3f} · {:.2f}".format(*r.median_ms())),
    ("setup s", lambda r: f"{r.setup_seconds:.3f}"),
    ("store s", lambda r: f"{r.store_seconds:.3f}"),
)


def title(rows: Sequence[AlgorithmOverhead]) -> str:
    """What the rows measured, in one line."""
    first = rows[0]
    pops = sorted({r.pop_size for r in rows})
    return (
        f"problem {first.problem}, budget {first.budget} evaluations, pop_size "
        f"{'/'.join(map(str, pops))}; own = harness + algorithm; ms/gen are medians"
    )


def table_lines(rows: Sequence[AlgorithmOverhead]) -> list[str]:
    """A plain-text table, one row per run."""
    cells = [[cell(r) for _, cell in _COLUMNS] for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, (h, _) in enumerate(_COLUMNS)]

    def line(values: Sequence[str]) -> str:
        first = values[0].ljust(widths[0])
        rest = (v.rjust(w) for v, w in zip(values[1:], widths[1:], strict=True))
        return "  ".join([first, *rest]).rstrip()

    return [line([h for h, _ in _COLUMNS]), *(line(c) for c in cells)]


def markdown_table(rows: Sequence[AlgorithmOverhead]) -> str:
    """The same table in markdown, for docs/measurements.md."""
    head = "| " + " | ".join(h for h, _ in _COLUMNS) + " |"
    rule = "|" + "|".join("---" if i < 2 else "--:" for i in range(len(_COLUMNS))) + "|"
    body = ["| " + " | ".join(cell(r) for _, cell in _COLUMNS) + " |" for r in rows]
    return "\n".join([head, rule, *body])
