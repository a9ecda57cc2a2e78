"""Our studies of the harness's own cost (docs/measurements.md), beside ``bench overhead``.

**The mopso-paper report**, :func:`measure` (``python -m studies overhead-paper``):

1. A real run of ``mopso-paper`` (n_P = 1000, n_R = 1500) on the robot problem: wall time per
   iteration split into the evaluation of the swarm and everything else (leaders, flight,
   mutation, personal bests, repository, pymoo's bookkeeping).
2. The worst case of the repository: 1500 members and 1000 candidates, all mutually
   non-dominated (points on the unit sphere), so every update merges, filters and truncates
   the full 2500 points; plus leader selection for 1000 particles.

**pymoo's loop against a campaign's cell**, :func:`against_pymoo` (``python -m studies
against-pymoo``): the same algorithm and seeds run by pymoo's ``minimize`` on the bare problem
and as ``bench run`` runs them.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymoo.optimize import minimize

import algorithms
from algorithms.mopso import PAPER, Repository
from benchmark import plugins
from benchmark.experiments.cells import plan
from benchmark.experiments.config import Experiment
from benchmark.experiments.options import DEFAULT_BUDGET
from benchmark.experiments.runner import build_problem, execute
from benchmark.measure.overhead import DEFAULT_CHECKPOINTS, default_pop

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
    size = pop if pop is not None else default_pop(entry.tags, entry.options)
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
