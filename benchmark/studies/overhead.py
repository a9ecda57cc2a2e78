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

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from algorithms.mopso import Repository

from ..experiments.cells import plan
from ..experiments.config import Experiment
from ..experiments.runner import execute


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


def measure(problem_name: str = "paper", iterations: int = 20, seed: int = 0) -> OverheadReport:
    """Both measurements; the run goes through the experiments' per-run executor (pymoo gets
    ``seed`` itself), whose problem wrapper times every ``evaluate`` call."""
    exp = Experiment(
        name="overhead",
        problems=[problem_name],
        algorithms=["mopso-paper"],
        seed_list=[seed],
        budget=1000 * (iterations + 1),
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
        eval_ms=float(np.median(evals[1:]) * 1e3),  # the first also loads the compiled rollout
        overhead_ms_median=float(np.median(over) * 1e3),
        overhead_ms_max=float(np.max(over) * 1e3),
        mopso_ms=alg.overhead_seconds / len(result.batches) * 1e3,
        repository_size=len(alg.repository),
        worst_update_ms=worst_update * 1e3,
        worst_leaders_ms=worst_leaders * 1e3,
    )
