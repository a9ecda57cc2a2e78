"""``bench overhead``: the MOPSO's own cost per iteration against one swarm evaluation.

Two measurements, same process:

1. A real run of ``mopso-paper`` (n_P = 1000, n_R = 1500) on the robot problem: wall time per
   iteration split into the evaluation of the swarm and everything else (leaders, flight,
   mutation, personal bests, repository, pymoo's bookkeeping).
2. The worst case of the repository: 1500 members and 1000 candidates, all mutually
   non-dominated (points on the unit sphere), so every update merges, filters and truncates
   the full 2500 points; plus leader selection for 1000 particles.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pymoo.core.callback import Callback
from pymoo.optimize import minimize

import algorithms
import problems
from algorithms.mopso import Repository


@dataclass(frozen=True)
class OverheadReport:
    problem: str
    iterations: int
    eval_ms: float
    overhead_ms_median: float
    overhead_ms_max: float
    mopso_ms: float
    repository_size: int
    worst_update_ms: float
    worst_leaders_ms: float

    def lines(self) -> list[str]:
        return [
            f"mopso-paper (n_P = 1000, n_R = 1500) on {self.problem}, {self.iterations} iterations:",
            f"  evaluation of the swarm     {self.eval_ms:8.1f} ms per iteration (median)",
            f"  algorithm's own work        {self.overhead_ms_median:8.1f} ms median, {self.overhead_ms_max:.1f} ms max "
            f"({self.overhead_ms_median / self.eval_ms:.1%} of an evaluation)",
            f"    of which the MOPSO's code {self.mopso_ms:8.1f} ms (leaders, flight, mutation, personal bests, repository);",
            "    the rest is pymoo's Population/Individual bookkeeping around every evaluation",
            f"  repository at the end       {self.repository_size} members",
            "worst case, 1500 members + 1000 mutually non-dominated candidates (3 objectives):",
            f"  repository update           {self.worst_update_ms:8.1f} ms",
            f"  leader selection (1000)     {self.worst_leaders_ms:8.1f} ms",
        ]


class _Timer(Callback):
    def __init__(self) -> None:
        super().__init__()
        self.stamps: list[float] = []

    def notify(self, algorithm: object) -> None:
        self.stamps.append(time.perf_counter())


def measure(problem_name: str = "paper", iterations: int = 20, seed: int = 0) -> OverheadReport:
    problem = problems.get_problem(problem_name)
    problem.evaluate(
        np.random.default_rng(seed).uniform(problem.xl, problem.xu, (10, problem.n_var))
    )
    eval_times: list[float] = []
    inner = problem._evaluate

    def timed(x, out, *args, **kwargs):
        start = time.perf_counter()
        inner(x, out, *args, **kwargs)
        eval_times.append(time.perf_counter() - start)

    problem._evaluate = timed
    timer = _Timer()
    alg = algorithms.create("mopso-paper")
    res = minimize(problem, alg, ("n_eval", 1000 * (iterations + 1)), seed=seed, callback=timer)
    walls = np.diff(timer.stamps)
    evals = np.array(eval_times[1 : len(walls) + 1])
    over = walls - evals

    rng = np.random.default_rng(seed)
    pts = np.abs(rng.normal(size=(2500, 3)))
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    repo = Repository(1500, 30)
    repo.update(pts[:1500], pts[:1500], np.zeros((1500, 1)), np.zeros(1500), rng)
    start = time.perf_counter()
    for _ in range(5):
        fresh = Repository(1500, 30)
        fresh.x, fresh.f, fresh.g, fresh.cv = repo.x, repo.f, repo.g, repo.cv
        fresh.payload = repo.payload
        fresh.lower, fresh.upper = repo.lower, repo.upper
        fresh.update(pts[1500:], pts[1500:], np.zeros((1000, 1)), np.zeros(1000), rng)
    worst_update = (time.perf_counter() - start) / 5
    start = time.perf_counter()
    for _ in range(5):
        repo.select_leaders(1000, rng)
    worst_leaders = (time.perf_counter() - start) / 5
    return OverheadReport(
        problem=problem_name,
        iterations=len(walls),
        eval_ms=float(np.median(evals) * 1e3),
        overhead_ms_median=float(np.median(over) * 1e3),
        overhead_ms_max=float(np.max(over) * 1e3),
        mopso_ms=res.algorithm.overhead_seconds / (len(walls) + 1) * 1e3,
        repository_size=len(res.algorithm.repository),
        worst_update_ms=worst_update * 1e3,
        worst_leaders_ms=worst_leaders * 1e3,
    )
