"""``bench perf``: throughput of every rollout evaluator on this CPU, measured in one process.

For one population of random decision vectors (uniform in the bounds, fixed seed) on a
trajectory problem it measures:

1. the one-time cost of getting each compiled library (scalar C and every SIMD width this CPU
   runs) into an empty cache (C/C++ generation and compilation), and the load time of the
   default path from a warm cache;
2. rollouts per second of every compiled path at ``threads`` threads and at one thread, the
   repeats interleaved across paths (so drift of the machine's speed hits all alike), best kept,
   with NumPy's BLAS limited to one thread so its idle threads cannot steal the cores;
3. rollouts per second of CasADi's virtual machine on the same function;
4. with a ``numpy_rollout`` (the tests' independent NumPy implementation, which
   ``python -m studies perf`` passes), its rollouts per second vectorised over the population,
   on a subset if ``numpy_pop`` is smaller;
5. whether each path's F and G are bit-identical to the scalar C path's (rows compared; NaN
   equals NaN), the NumPy implementation's agreement, the default path and peak memory;
6. where one time step's arithmetic goes (SX instruction counts of kinematics, Jacobian,
   clearance, IK solve, RNEA: :func:`problems.planning.point.step_operations`), which is
   what separates two arms on the same code path (the Panda's 13 capsules against 4);
7. the scene as run-time parameters (:class:`~problems.planning.scene.SceneLayout`): rollouts
   per second of the problem's parametric evaluator on the default path next to the
   constant-scene rollout compiled for the same scene (the baseline: the scene's numbers baked
   into the source), repeats interleaved, whether their F and G agree bit for bit, and the
   setup seconds of a first problem (compiling its library into the empty cache) and of a
   second instance of the same signature (the first obstacle moved 5 cm: no build, no compile).
"""

from __future__ import annotations

import json
import platform
import resource
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from threadpoolctl import threadpool_limits

import problems
from problems.planning import simd, toolchain
from problems.planning.compiled import BatchEvaluator, BoundEvaluator
from problems.planning.point import step_operations
from problems.planning.problem import TrajectoryProblem
from problems.planning.rollout import build_rollout
from problems.planning.settings import Box, CapsuleObstacle, PlanningSettings, Sphere
from problems.robot.model import RobotModel


@dataclass(frozen=True)
class PathFigures:
    """One evaluation path: rollouts/s at all threads and at one, compile time into an empty
    cache (s; 0 for the VM), and how many of the rows gave bit-identical F and G to scalar C."""

    path: str
    per_s: float
    per_s_1thread: float
    compile_seconds: float
    identical_rows: int


@dataclass(frozen=True)
class SceneFigures:
    """The parametric evaluator against the constant-scene baseline on the default path:
    rollouts/s of each at all threads and at one (best of interleaved repeats; the one-thread
    ratio is the steadier on a loaded machine), rows with the same bits, the length of p,
    and the setup seconds (construction to a ready evaluator) of a first problem and of a
    second instance of the same signature."""

    constant_per_s: float
    parametric_per_s: float
    constant_per_s_1thread: float
    parametric_per_s_1thread: float
    identical_rows: int
    n_parameters: int
    first_setup_seconds: float
    second_setup_seconds: float
    second_compiled: int


@dataclass(frozen=True)
class PerfReport:
    problem: str
    n_steps: int
    population: int
    threads: int
    cpu: str
    default_path: str
    load_seconds: float
    paths: tuple[PathFigures, ...]
    numpy_per_s: float
    numpy_population: int
    max_rel_diff_numpy: float
    rows_left_out_numpy: int
    peak_rss_mb: float
    step_operations: dict[str, int]
    scene: SceneFigures

    def figures(self, path: str) -> PathFigures:
        return next(p for p in self.paths if p.path == path)

    def lines(self) -> list[str]:
        r = self
        scalar = r.figures("scalar")
        out = [
            f"problem {r.problem}, N = {r.n_steps} steps, population {r.population}, "
            f"{r.threads} thread(s); CPU: {r.cpu}",
            f"  default path: {r.default_path} (warm-cache load {r.load_seconds:.3f} s)",
            f"  {'path':10s} {'compile':>8s} {f'{r.threads} thr/s':>11s} {'1 thr/s':>9s} "
            f"{'vs scalar':>9s}"
            + (f" {'vs NumPy':>9s}" if r.numpy_population else "")
            + "  F, G vs scalar C",
        ]
        for p in r.paths:
            compile_s = f"{p.compile_seconds:7.2f}s" if p.path != "vm" else "      –"
            same = (
                "bit-identical"
                if p.identical_rows == r.population
                else f"{r.population - p.identical_rows} of {r.population} rows differ"
            )
            out.append(
                f"  {p.path:10s} {compile_s:>8s} {p.per_s:11,.0f} {p.per_s_1thread:9,.0f} "
                f"{p.per_s / scalar.per_s:8.2f}x"
                + (f" {p.per_s / r.numpy_per_s:8.1f}x" if r.numpy_population else "")
                + f"  {same}"
            )
        out += (
            [
                f"  {'NumPy':10s} {'':>8s} {r.numpy_per_s:11,.0f} {'':>9s} "
                f"{r.numpy_per_s / scalar.per_s:8.3f}x {1:8.1f}x  (P = {r.numpy_population})",
                f"  NumPy vs scalar C: max relative difference of F {r.max_rel_diff_numpy:.1e} "
                f"({r.rows_left_out_numpy} diverged/chaotic rows left out)",
            ]
            if r.numpy_population
            else ["  NumPy: not run (no NumPy rollout given, or the scene has capsule obstacles)"]
        )
        out += [
            f"  peak resident memory {r.peak_rss_mb:.0f} MB",
        ]
        sc = r.scene
        same = (
            "same F, G bits"
            if sc.identical_rows == r.population
            else f"{r.population - sc.identical_rows} of {r.population} rows differ"
        )
        out += [
            f"  scene as parameters ({sc.n_parameters} values), {r.default_path}: "
            f"{sc.parametric_per_s:,.0f}/s against {sc.constant_per_s:,.0f}/s with the scene "
            f"compiled in ({sc.parametric_per_s / sc.constant_per_s:.3f}x), at 1 thread "
            f"{sc.parametric_per_s_1thread:,.0f}/s against {sc.constant_per_s_1thread:,.0f}/s "
            f"({sc.parametric_per_s_1thread / sc.constant_per_s_1thread:.3f}x); {same}",
            f"  setup: first problem {sc.first_setup_seconds:.2f} s (its library compiled), a "
            f"second scene of the signature {sc.second_setup_seconds:.3f} s "
            f"({sc.second_compiled} compiled)",
        ]
        total = sum(r.step_operations.values())
        out.append(
            f"  one time step: {total:,} SX instructions ("
            + ", ".join(f"{k} {v / total:.0%}" for k, v in r.step_operations.items())
            + ")"
        )
        return out


def _best_rate(fn: Callable[[], object], n: int, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return n / best


def _rel_diff(a: np.ndarray, b: np.ndarray) -> tuple[float, int]:
    """Largest relative difference of F over rows that stay regular on both sides, and the
    number of rows left out (non-finite, or f3 > 1e12: the near-singular cosine denominators,
    whose diverging IK is chaotic, so rounding-level differences change the outcome)."""
    ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
    ok &= (np.abs(a[:, 2]) < 1e12) & (np.abs(b[:, 2]) < 1e12)
    rel = np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-12)
    worst = rel.max(axis=1)
    # a regular row on one side that diverged on the other is counted, not averaged in
    agree = ok & (worst < 1e-6)
    return (float(worst[agree].max()) if agree.any() else float("nan")), int((~agree).sum())


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _identical_rows(a: list[np.ndarray], b: list[np.ndarray]) -> int:
    same = np.ones(len(a[0]), dtype=bool)
    for u, v in zip(a, b, strict=True):
        same &= ((u.view(np.int64) == v.view(np.int64)) | (np.isnan(u) & np.isnan(v))).all(axis=1)
    return int(same.sum())


#: an independent rollout: ``(robot, settings, x (m, n_var)) -> (F (m, n_obj), G (m, n_constr))``
RolloutFn = Callable[[RobotModel, PlanningSettings, np.ndarray], tuple[np.ndarray, np.ndarray]]

#: the timed evaluators of one compiled path: at ``threads`` threads and at one thread
Pair = tuple[BatchEvaluator, BatchEvaluator]


def measure(
    problem_name: str = "paper",
    population: int = 1000,
    n_steps: int | None = None,
    repeats: int = 5,
    threads: int | None = None,
    numpy_pop: int | None = None,
    numpy_rollout: RolloutFn | None = None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> PerfReport:
    """Run the measurements described in the module docstring."""
    say = progress or (lambda _msg: None)
    steps = {} if n_steps is None else {"n_steps": n_steps}  # None: the problem's own grid
    problem = problems.get_problem(problem_name, threads=threads, **steps)
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError(f"bench perf needs a robot problem; {problem_name!r} is not one")
    rng = np.random.default_rng(seed)
    x = rng.uniform(problem.xl, problem.xu, (population, problem.n_var))
    robot, settings = problem.robot, problem.settings
    fast = build_rollout(robot, settings).function

    with tempfile.TemporaryDirectory(prefix="trajbench-perf-") as tmp, threadpool_limits(1):
        cache = Path(tmp)
        evaluators, compile_s = _compile_paths(fast, threads, cache, say)
        start = time.perf_counter()
        # a second build of the same function: what a fresh problem pays with a warm cache
        default = BatchEvaluator(
            build_rollout(robot, settings).function, "compiled", threads, cache
        )
        load_seconds = time.perf_counter() - start
        outputs = {name: ev.evaluate(x) for name, (ev, _) in evaluators.items()}
        say(f"timing {', '.join(evaluators)} ({repeats} interleaved repeats) ...")
        best = _interleaved_best_seconds(evaluators, x, repeats)
        say("timing the scene as parameters against the constant scene ...")
        scene = _scene_parameters(problem, evaluators[default.path], x, cache, repeats)
        say("timing the CasADi virtual machine ...")
        outputs["vm"], vm_rates = _time_vm(fast, x, threads)

    m = population if numpy_pop is None else min(numpy_pop, population)
    if numpy_rollout is not None and all(isinstance(obs, Sphere) for obs in settings.obstacles):
        say(f"timing the NumPy implementation on {m} rollouts ...")
        f_numpy, rate_numpy = _time_numpy(numpy_rollout, robot, settings, x[:m])
    else:  # none given, or capsules (the NumPy reference handles spheres only)
        m, f_numpy, rate_numpy = 0, np.empty((0, 3)), float("nan")

    scalar = outputs["scalar"]
    figures = [
        PathFigures(
            name,
            population / best[(name, 0)],
            population / best[(name, 1)],
            compile_s[name],
            _identical_rows(outputs[name], scalar),
        )
        for name in evaluators
    ]
    figures.append(PathFigures("vm", *vm_rates, 0.0, _identical_rows(outputs["vm"], scalar)))
    diff_numpy, left_out = _rel_diff(scalar[0][:m], f_numpy)
    return PerfReport(
        problem=problem_name,
        n_steps=problem.settings.n_steps,
        population=population,
        threads=default.threads,
        cpu=cpu_model(),
        default_path=default.path,
        load_seconds=load_seconds,
        paths=tuple(figures),
        numpy_per_s=rate_numpy,
        numpy_population=m,
        max_rel_diff_numpy=diff_numpy,
        rows_left_out_numpy=left_out,
        peak_rss_mb=_peak_rss_mb(),
        step_operations=step_operations(robot, settings),
        scene=scene,
    )


def moved_first_obstacle(settings: PlanningSettings, shift: float = 0.05) -> PlanningSettings:
    """``settings`` with the first obstacle moved ``shift`` m along x: another scene of the
    same obstacle signature."""
    first, *rest = settings.obstacles
    dx = np.array([shift, 0.0, 0.0])
    moved: Sphere | CapsuleObstacle | Box
    if isinstance(first, Sphere | Box):
        moved = replace(first, center=tuple(np.add(first.center, dx)))
    else:
        moved = replace(
            first, start=tuple(np.add(first.start, dx)), end=tuple(np.add(first.end, dx))
        )
    return replace(settings, obstacles=(moved, *rest))


def _scene_parameters(
    problem: TrajectoryProblem,
    constant: Pair,
    x: np.ndarray,
    cache: Path,
    repeats: int,
) -> SceneFigures:
    """Item 7 of the module docstring: ``constant`` is the constant-scene rollout on the
    default path at all threads and at one (compiled into ``cache``), the parametric problems
    are built fresh there."""

    def setup(
        settings: PlanningSettings, threads: int | None = problem.threads
    ) -> tuple[TrajectoryProblem, float, int]:
        start, before = time.perf_counter(), toolchain.build_counts()["compiled"]
        built = TrajectoryProblem(
            problem.robot, settings, threads=threads, cache_dir=cache, name=problem.name
        )
        built.evaluator  # noqa: B018 - building it is what is timed
        compiled = toolchain.build_counts()["compiled"] - before
        return built, time.perf_counter() - start, compiled

    first, first_s, _ = setup(problem.settings)
    _, second_s, second_compiled = setup(moved_first_obstacle(problem.settings))
    one_thread = setup(problem.settings, threads=1)[0].evaluator
    timed: dict[tuple[str, int], BatchEvaluator | BoundEvaluator] = {
        ("constant", 0): constant[0],
        ("parametric", 0): first.evaluator,
        ("constant", 1): constant[1],
        ("parametric", 1): one_thread,
    }
    same = _identical_rows(first.evaluator.evaluate(x), constant[0].evaluate(x))
    best = dict.fromkeys(timed, np.inf)
    for _ in range(repeats):
        for key, ev in timed.items():
            t0 = time.perf_counter()
            ev.evaluate(x)
            best[key] = min(best[key], time.perf_counter() - t0)
    rate = {key: len(x) / seconds for key, seconds in best.items()}
    return SceneFigures(
        constant_per_s=rate[("constant", 0)],
        parametric_per_s=rate[("parametric", 0)],
        constant_per_s_1thread=rate[("constant", 1)],
        parametric_per_s_1thread=rate[("parametric", 1)],
        identical_rows=same,
        n_parameters=first.scene_values.size,
        first_setup_seconds=first_s,
        second_setup_seconds=second_s,
        second_compiled=second_compiled,
    )


def _compile_paths(
    function: ca.Function, threads: int | None, cache: Path, say: Callable[[str], None]
) -> tuple[dict[str, Pair], dict[str, float]]:
    """Every compiled path this CPU runs (scalar C, then each SIMD width), built into the
    empty ``cache``: their evaluators by path name, and the seconds each build took."""
    evaluators: dict[str, Pair] = {}
    compile_s: dict[str, float] = {}
    for width in [1, *simd.cpu_lane_widths()]:
        say(f"compiling the {'scalar' if width == 1 else f'{width}-lane'} path ...")
        start = time.perf_counter()
        full = BatchEvaluator(function, "compiled", threads, cache, lanes=width)
        compile_s[full.path] = time.perf_counter() - start
        evaluators[full.path] = (full, BatchEvaluator(function, "compiled", 1, cache, lanes=width))
    return evaluators, compile_s


def _interleaved_best_seconds(
    evaluators: dict[str, Pair], x: np.ndarray, repeats: int
) -> dict[tuple[str, int], float]:
    """The best time (s) to evaluate ``x`` for each path name and thread setting (0 = all,
    1 = one thread), the repeats interleaved across paths so drift hits all alike."""
    best = {(name, k): np.inf for name in evaluators for k in (0, 1)}
    for rep in range(repeats):
        for name, pair in evaluators.items():
            for k, ev in enumerate(pair):
                if k == 1 and rep >= max(1, repeats // 2):
                    continue  # one thread is slow and steadier: fewer repeats
                t0 = time.perf_counter()
                ev.evaluate(x)
                best[(name, k)] = min(best[(name, k)], time.perf_counter() - t0)
    return best


def _time_vm(
    function: ca.Function, x: np.ndarray, threads: int | None
) -> tuple[list[np.ndarray], tuple[float, float]]:
    """The VM's outputs for ``x`` and its rollouts/s at ``threads`` threads and at one (the
    latter on a quarter of the rows: it is slow)."""
    population = len(x)
    vm = BatchEvaluator(function, "vm", threads)
    outputs = vm.evaluate(x)
    rate = _best_rate(lambda: vm.evaluate(x), population, 1)
    vm_1 = BatchEvaluator(function, "vm", 1)
    quarter = max(1, population // 4)
    rate_1 = _best_rate(lambda: vm_1.evaluate(x[:quarter]), quarter, 1)
    return outputs, (rate, rate_1)


def _time_numpy(
    numpy_rollout: RolloutFn, robot: RobotModel, settings: PlanningSettings, x: np.ndarray
) -> tuple[np.ndarray, float]:
    """F (m, n_obj) of the NumPy implementation for ``x`` (m, n_var) and its rollouts/s,
    after a warm-up on the first 20 rows."""
    numpy_rollout(robot, settings, x[:20])
    start = time.perf_counter()
    f, _ = numpy_rollout(robot, settings, x)
    return f, len(x) / (time.perf_counter() - start)


def _peak_rss_mb() -> float:
    """This process's peak resident memory (MB; ``ru_maxrss`` is bytes on macOS, KiB on Linux)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024


def to_json(report: PerfReport) -> str:
    return json.dumps(asdict(report), indent=2)


@dataclass(frozen=True)
class InstanceRate:
    """One problem of ``bench perf --suite``: rollouts/s on the default path at all threads
    and at one, its setup seconds (problem built and its evaluator ready) and how many
    libraries that setup compiled."""

    label: str
    signature: str
    path: str
    per_s: float
    per_s_1thread: float
    setup_seconds: float
    compiled: int


def suite_rates(
    suite: str = "trajectory-v1",
    population: int = 1000,
    repeats: int = 5,
    threads: int | None = None,
    baseline: str = "paper",
    progress: Callable[[str], None] | None = None,
) -> list[InstanceRate]:
    """Rollouts/s of ``baseline`` and of the first instance of every arm and family of the
    robot suite ``suite`` (member labels ``arm/family/tier/index``), measured in this process
    on one population of ``population`` uniform random ξ (seed 0), the repeats interleaved
    across the problems (best kept). The first row is the baseline. Raises ``ValueError`` for
    a suite without robot problems."""
    members = problems.suite_members(suite)
    chosen: dict[str, problems.SuiteMember] = {}
    for m in members:
        parts = m.label.split("/")
        if len(parts) == 4:
            chosen.setdefault("/".join(parts[:2]), m)
    if not chosen:
        raise ValueError(
            f"suite {suite!r} has no robot instances labelled arm/family/tier/index; "
            "bench perf --suite measures a robot suite such as trajectory-v1"
        )
    specs: list[tuple[str, str, dict[str, Any]]] = [(baseline, baseline, {})] + [
        (m.label, m.problem, dict(m.options)) for m in chosen.values()
    ]
    built: list[tuple[str, TrajectoryProblem, TrajectoryProblem, float, int]] = []
    for label, name, options in specs:
        if progress:
            progress(f"setting up {label}")
        start, before = time.perf_counter(), toolchain.build_counts()["compiled"]
        problem = problems.get_problem(name, threads=threads, **options)
        if not isinstance(problem, TrajectoryProblem):
            raise ValueError(f"{label!r} is not a robot problem; bench perf measures rollouts")
        problem.evaluator  # noqa: B018 - building it is what is timed
        seconds = time.perf_counter() - start
        compiled = toolchain.build_counts()["compiled"] - before
        single = problems.get_problem(name, threads=1, **options)
        assert isinstance(single, TrajectoryProblem)
        built.append((label, problem, single, seconds, compiled))
    x = np.random.default_rng(0).uniform(built[0][1].xl, built[0][1].xu, (population, 12))
    best = {(label, k): np.inf for label, *_ in built for k in (0, 1)}
    with threadpool_limits(1):
        for rep in range(repeats):
            if progress:
                progress(f"repeat {rep + 1}/{repeats}")
            for label, problem, single, _, _ in built:
                for k, ev in enumerate((problem.evaluator, single.evaluator)):
                    t0 = time.perf_counter()
                    ev.evaluate(x)
                    best[(label, k)] = min(best[(label, k)], time.perf_counter() - t0)
    return [
        InstanceRate(
            label=label,
            signature=problem.evaluator_signature,
            path=problem.evaluator.path,
            per_s=population / best[(label, 0)],
            per_s_1thread=population / best[(label, 1)],
            setup_seconds=seconds,
            compiled=compiled,
        )
        for label, problem, _, seconds, compiled in built
    ]


def suite_rate_lines(rates: list[InstanceRate], population: int) -> list[str]:
    """``bench perf --suite``'s table: rollouts/s and the ratio to the baseline (first row)."""
    base = rates[0]
    out = [
        f"rollouts/s of one instance per family beside {base.label}, population {population}, "
        f"path {base.path}; CPU: {cpu_model()}",
        "| problem | rollouts/s | vs "
        + base.label
        + " | 1 thread/s | vs "
        + base.label
        + " | setup (s) | compiled |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rates:
        out.append(
            f"| {r.label} | {r.per_s:,.0f} | {r.per_s / base.per_s:.2f}× | "
            f"{r.per_s_1thread:,.0f} | {r.per_s_1thread / base.per_s_1thread:.2f}× | "
            f"{r.setup_seconds:.2f} | {r.compiled} |"
        )
    return out
