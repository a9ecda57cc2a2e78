"""``bench overhead``: the optimisers' own time against the evaluations, per generation.

**Any registered algorithm** (built-ins and plug-ins), :func:`measure_algorithms`: one run
per algorithm exactly as a campaign's cell runs it (the same configuration, the same
:func:`~benchmark.experiments.runner.run_algorithm`), its wall time split per generation (one
``evaluate`` call) into the evaluation, the harness (the run's archive, its snapshots, the
wrapper's pymoo interface) and the algorithm (everything else: its own arithmetic and
pymoo's object model around it), plus the problem's set-up and the store's write of the
result (into a temporary store, with the real store code). Either the registry's
implementation or the reference pymoo flow it reproduces, or both side by side.

**The mopso-paper report**, :func:`measure` (``bench overhead`` without ``--algo``):

1. A real run of ``mopso-paper`` (n_P = 1000, n_R = 1500) on the robot problem: wall time per
   iteration split into the evaluation of the swarm and everything else (leaders, flight,
   mutation, personal bests, repository, pymoo's bookkeeping).
2. The worst case of the repository: 1500 members and 1000 candidates, all mutually
   non-dominated (points on the unit sphere), so every update merges, filters and truncates
   the full 2500 points; plus leader selection for 1000 particles.
"""

from __future__ import annotations

import dataclasses
import itertools
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pymoo.optimize import minimize

import algorithms
from algorithms.mopso import PAPER, Repository

from .. import plugins
from ..experiments.cells import Cell, plan
from ..experiments.config import Experiment
from ..experiments.options import DEFAULT_BUDGET, ExperimentOptions
from ..experiments.runner import (
    build_algorithm,
    build_problem,
    execute,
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


#: the paper's swarm and repository (the ``mopso-paper`` entry's scale)
N_P, N_R = PAPER.pop_size, PAPER.archive_size


@dataclass(frozen=True)
class OverheadReport:
    problem: str
    iterations: int
    eval_ms: float
    overhead_ms_median: float
    overhead_ms_max: float
    mopso_ms: float
    harness_ms: float
    repository_size: int
    worst_update_ms: float
    worst_leaders_ms: float

    def lines(self) -> list[str]:
        return [
            f"mopso-paper (n_P = {N_P}, n_R = {N_R}) on {self.problem}, {self.iterations} iterations:",
            f"  evaluation of the swarm     {self.eval_ms:8.1f} ms per iteration (median)",
            f"  algorithm's own work        {self.overhead_ms_median:8.1f} ms median, {self.overhead_ms_max:.1f} ms max "
            f"({self.overhead_ms_median / self.eval_ms:.1%} of an evaluation)",
            f"    of which the MOPSO's code {self.mopso_ms:8.1f} ms (leaders, flight, mutation, personal bests, repository);",
            f"    of which the harness      {self.harness_ms:8.1f} ms (the run's archive, its snapshots, the evaluate interface);",
            "    the rest is pymoo's Population/Individual bookkeeping around every evaluation",
            f"  repository at the end       {self.repository_size} members",
            f"worst case, {N_R} members + {N_P} mutually non-dominated candidates (3 objectives):",
            f"  repository update           {self.worst_update_ms:8.1f} ms",
            f"  leader selection ({N_P})     {self.worst_leaders_ms:8.1f} ms",
        ]


def measure(problem_name: str = "paper", iterations: int = 20, seed: int = 0) -> OverheadReport:
    """Both measurements; the run goes through the experiments' per-run executor (pymoo gets
    ``seed`` itself), whose problem wrapper times every ``evaluate`` call."""
    exp = Experiment(
        name="overhead",
        problems=[problem_name],
        algorithms=["mopso-paper"],
        seed_list=[seed],
        budget=N_P * (iterations + 1),
        checkpoints=1,
    )
    cell = plan(exp)[0]
    result = execute(cell.key, dataclasses.replace(cell.config, run_seed=seed), keep_algorithm=True)
    if result.status != "ok":
        raise RuntimeError(f"the mopso-paper run failed:\n{result.error}")
    starts = np.array([b[0] for b in result.batches])
    evals = np.array([b[1] for b in result.batches])
    # one iteration = evaluate a swarm, then the algorithm's own work up to the next evaluate
    walls = np.diff(starts)
    over = walls - evals[:-1]
    alg = result.algorithm

    worst_update, worst_leaders = repository_worst_case(seed)
    return OverheadReport(
        problem=problem_name,
        iterations=len(walls),
        eval_ms=float(np.median(evals[1:]) * 1e3),  # the first also loads the compiled rollout
        overhead_ms_median=float(np.median(over) * 1e3),
        overhead_ms_max=float(np.max(over) * 1e3),
        mopso_ms=alg.overhead_seconds / len(result.batches) * 1e3,
        harness_ms=result.timings["harness_seconds"] / len(result.batches) * 1e3,
        repository_size=len(alg.repository),
        worst_update_ms=worst_update * 1e3,
        worst_leaders_ms=worst_leaders * 1e3,
    )


def repository_worst_case(seed: int = 0) -> tuple[float, float]:
    """Seconds of one repository update of n_R members with n_P candidates, all mutually
    non-dominated (3 objectives), and of one leader selection for n_P particles (the paper's
    scale: :data:`algorithms.mopso.config.PAPER`)."""
    rng = np.random.default_rng(seed)
    pts = np.abs(rng.normal(size=(N_R + N_P, 3)))
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    repo = Repository(N_R, 30)
    repo.update(pts[:N_R], pts[:N_R], np.zeros((N_R, 1)), np.zeros(N_R), rng)
    start = time.perf_counter()
    for _ in range(5):
        fresh = Repository(N_R, 30)
        fresh.x, fresh.f, fresh.g, fresh.cv = repo.x, repo.f, repo.g, repo.cv
        fresh.payload = repo.payload
        fresh.lower, fresh.upper = repo.lower, repo.upper
        fresh.update(pts[N_R:], pts[N_R:], np.zeros((N_P, 1)), np.zeros(N_P), rng)
    worst_update = (time.perf_counter() - start) / 5
    start = time.perf_counter()
    for _ in range(5):
        repo.select_leaders(N_P, rng)
    worst_leaders = (time.perf_counter() - start) / 5
    return worst_update, worst_leaders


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
            size = pop if pop is not None else _default_pop(entry.tags, entry.options)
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


def _default_pop(tags: frozenset[str], options: Mapping[str, Any]) -> int:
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


@dataclass(frozen=True)
class AgainstPymoo:
    """Per seed: seconds of pymoo's own loop and of the campaign's cell for one algorithm.

    ``pymoo_seconds`` (k,): ``minimize`` of the reference flow (``create_reference``: pymoo's
    class with our budget and front adapters) on the bare problem, no archive; ``ours`` (k,):
    the cell's run as ``bench run`` executes it (problem set-up, the registry's
    implementation, the archive and checkpoints; the store's write excluded)."""

    algorithm: str
    problem: str
    budget: int
    pop_size: int
    seeds: tuple[int, ...]
    pymoo_seconds: np.ndarray
    ours_seconds: np.ndarray

    def lines(self) -> list[str]:
        raw, ours = float(self.pymoo_seconds.sum()), float(self.ours_seconds.sum())
        n = len(self.seeds)
        return [
            f"{self.algorithm} on {self.problem}, pop {self.pop_size}, {self.budget} evaluations, "
            f"{n} seeds (pymoo seeds {', '.join(map(str, self.seeds))}):",
            f"  pymoo's loop (minimize, reference flow, no archive)  {raw:7.2f} s  "
            f"({raw / n:.3f} s per run)",
            f"  trajbench's cell (bench run's run, archive included)  {ours:7.2f} s  "
            f"({ours / n:.3f} s per run)",
            f"  speed-up: {raw / ours:.2f}x",
        ]


def against_pymoo(
    name: str,
    problem: str = "zdt1",
    *,
    seeds: int = 10,
    pop: int | None = None,
    budget: int = DEFAULT_BUDGET,
    checkpoints: int = DEFAULT_CHECKPOINTS,
    progress: Callable[[str], None] | None = None,
) -> AgainstPymoo:
    """``seeds`` runs of ``name`` both ways, alternately (pymoo's loop, then the cell, for
    each seed), after one short warm-up of each; the same pymoo seeds as a campaign's."""
    entry = plugins.resolve("algorithms", name)
    size = pop if pop is not None else _default_pop(entry.tags, entry.options)
    with tempfile.TemporaryDirectory(prefix="trajbench-overhead-") as tmp:
        exp = Experiment(
            name="overhead",
            out=Path(tmp),
            problems=[problem],
            algorithms=[(name, {"pop_size": size})],
            seeds=seeds,
            budget=budget,
            checkpoints=checkpoints,
        )
        cells = plan(exp)
    raw: list[float] = []
    ours: list[float] = []
    for i, cell in enumerate([cells[0], *cells]):
        warm = i == 0
        config = dataclasses.replace(cell.config, budget=2 * size) if warm else cell.config
        if progress and not warm:
            progress(f"overhead: {name} on {problem}, seed {config.run_seed} ({i} of {seeds})")
        inner = build_problem(config)
        alg = algorithms.create_reference(name, **dict(config.algorithm.options))
        start = time.perf_counter()
        minimize(inner, alg, ("n_eval", config.budget), seed=config.run_seed)
        elapsed = time.perf_counter() - start
        result = execute(cell.key, config)
        if result.status != "ok":
            raise RuntimeError(f"the {name} run failed:\n{result.error}")
        if not warm:
            raw.append(elapsed)
            ours.append(float(result.timings["wall_seconds"]))
    return AgainstPymoo(
        algorithm=name,
        problem=problem,
        budget=budget,
        pop_size=size,
        seeds=tuple(int(c.config.run_seed) for c in cells),
        pymoo_seconds=np.asarray(raw),
        ours_seconds=np.asarray(ours),
    )
