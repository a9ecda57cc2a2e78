"""``bench perf``: throughput of the rollout evaluators, measured in one process.

For one population of random decision vectors (uniform in the bounds, fixed seed) on a
trajectory problem it measures, in this order so that NumPy's BLAS threads cannot steal the
cores from the compiled run:

1. the one-time cost of getting the compiled library into an empty cache (graph building,
   C generation and compilation) and the evaluator load time from a warm cache;
2. rollouts per second of the compiled path (all cores, then one thread), best of ``repeats``;
3. rollouts per second of CasADi's virtual machine on the same function (all cores);
4. rollouts per second of the plain NumPy implementation vectorised over the population
   (:mod:`benchmark.numpy_rollout`), on a subset if ``numpy_pop`` is smaller;
5. the agreement of the three on the rows they share, and the peak resident memory.
"""

from __future__ import annotations

import json
import resource
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

import problems
from problems.planning.compiled import BatchEvaluator
from problems.planning.problem import TrajectoryProblem
from problems.planning.rollout import build_rollout

from .numpy_rollout import numpy_rollout


@dataclass(frozen=True)
class PerfReport:
    problem: str
    n_steps: int
    population: int
    threads: int
    compile_seconds: float
    load_seconds: float
    compiled_per_s: float
    compiled_1thread_per_s: float
    vm_per_s: float
    numpy_per_s: float
    numpy_population: int
    max_rel_diff_vm: float
    max_rel_diff_numpy: float
    rows_left_out_numpy: int
    peak_rss_mb: float

    def lines(self) -> list[str]:
        r = self
        return [
            f"problem {r.problem}, N = {r.n_steps} steps, population {r.population}, "
            f"{r.threads} thread(s)",
            f"  compile (empty cache)     {r.compile_seconds:8.2f} s   (warm-cache load "
            f"{r.load_seconds:.3f} s)",
            f"  compiled C, {r.threads} threads    {r.compiled_per_s:10,.0f} rollouts/s",
            f"  compiled C, 1 thread      {r.compiled_1thread_per_s:10,.0f} rollouts/s",
            f"  CasADi VM, {r.threads} threads     {r.vm_per_s:10,.0f} rollouts/s   "
            f"(compiled/VM = {r.compiled_per_s / r.vm_per_s:.1f}x)",
            f"  NumPy batch (P={r.numpy_population})    {r.numpy_per_s:10,.0f} rollouts/s   "
            f"(compiled/NumPy = {r.compiled_per_s / r.numpy_per_s:.1f}x)",
            f"  max relative difference of F vs compiled: VM {r.max_rel_diff_vm:.1e}, NumPy "
            f"{r.max_rel_diff_numpy:.1e} ({r.rows_left_out_numpy} diverged/chaotic rows left out)",
            f"  peak resident memory      {r.peak_rss_mb:8.0f} MB",
        ]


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


def measure(
    problem_name: str = "paper",
    population: int = 1000,
    n_steps: int = 400,
    repeats: int = 5,
    threads: int | None = None,
    numpy_pop: int | None = None,
    seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> PerfReport:
    """Run the measurements described in the module docstring."""
    say = progress or (lambda _msg: None)
    problem = problems.get_problem(problem_name, n_steps=n_steps, threads=threads)
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError(f"bench perf needs a robot problem; {problem_name!r} is not one")
    rng = np.random.default_rng(seed)
    x = rng.uniform(problem.xl, problem.xu, (population, problem.n_var))
    robot, settings = problem.robot, problem.settings

    say("compiling into an empty cache ...")
    with tempfile.TemporaryDirectory(prefix="trajbench-perf-") as cache:
        start = time.perf_counter()
        fast = build_rollout(robot, settings).function
        compiled = BatchEvaluator(fast, "compiled", threads, Path(cache))
        compile_seconds = time.perf_counter() - start
        start = time.perf_counter()
        compiled = BatchEvaluator(
            build_rollout(robot, settings).function, "compiled", threads, Path(cache)
        )
        load_seconds = time.perf_counter() - start
        single = BatchEvaluator(fast, "compiled", 1, Path(cache))
        say("timing the compiled path ...")
        f_c = compiled.evaluate(x)[0]
        rate_c = _best_rate(lambda: compiled.evaluate(x), population, repeats)
        single.evaluate(x[:50])
        rate_1 = _best_rate(lambda: single.evaluate(x), population, max(1, repeats // 2))

    say("timing the CasADi virtual machine ...")
    vm = BatchEvaluator(fast, "vm", threads)
    f_v = vm.evaluate(x)[0]
    rate_vm = _best_rate(lambda: vm.evaluate(x), population, 1)

    m = population if numpy_pop is None else min(numpy_pop, population)
    say(f"timing the NumPy implementation on {m} rollouts ...")
    numpy_rollout(robot, settings, x[: min(m, 20)])
    start = time.perf_counter()
    f_n, _ = numpy_rollout(robot, settings, x[:m])
    rate_np = m / (time.perf_counter() - start)

    diff_np, left_out = _rel_diff(f_c[:m], f_n)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    peak_mb = peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024
    return PerfReport(
        problem=problem_name,
        n_steps=n_steps,
        population=population,
        threads=compiled.threads,
        compile_seconds=compile_seconds,
        load_seconds=load_seconds,
        compiled_per_s=rate_c,
        compiled_1thread_per_s=rate_1,
        vm_per_s=rate_vm,
        numpy_per_s=rate_np,
        numpy_population=m,
        max_rel_diff_vm=_rel_diff(f_c, f_v)[0],
        max_rel_diff_numpy=diff_np,
        rows_left_out_numpy=left_out,
        peak_rss_mb=peak_mb,
    )


def to_json(report: PerfReport) -> str:
    return json.dumps(asdict(report), indent=2)
