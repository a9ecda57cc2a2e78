"""One run of one algorithm on one problem with one seed, and what it produces.

The problem is wrapped in :class:`ArchivingProblem`, which sees every evaluation, so the
run's output has archive semantics (as in COCO): the feasible non-dominated set of *all*
solutions the run evaluated, whatever the algorithm reports, plus snapshots of that archive
at fixed evaluation counts for anytime curves. Nothing here writes files; the caller stores
the :class:`RunResult` (see :mod:`benchmark.store`).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Mapping
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.problem import Problem
from pymoo.optimize import minimize
from threadpoolctl import threadpool_limits

import algorithms
import problems

from .. import plugins
from ..store import RunConfig, RunResult, as_tuples


class ArchivingProblem(Problem):
    """Delegates to ``inner`` and keeps the feasible non-dominated archive of every evaluation.

    Attributes after a run: ``n_eval``, ``n_feasible``, ``eval_seconds``, the archive
    ``X`` (k, n_var), ``F`` (k, n_obj), ``G`` (k, n_constr), ``snapshots``: a list of
    (n_eval, F copy) taken at the first batch that reaches each count of ``checkpoints``,
    ``batches``: (start, evaluation seconds, rows) of every ``evaluate`` call, and ``last``:
    (X, F, G) of the last batch, feasible or not (for a swarm: its final particles).
    """

    def __init__(self, inner: Problem, checkpoints: np.ndarray) -> None:
        super().__init__(
            n_var=inner.n_var,
            n_obj=inner.n_obj,
            n_ieq_constr=inner.n_ieq_constr,
            xl=inner.xl,
            xu=inner.xu,
        )
        self.inner = inner
        self.checkpoints = np.asarray(checkpoints, dtype=np.int64)
        self.n_eval = 0
        self.n_feasible = 0
        self.X = np.empty((0, inner.n_var))
        self.F = np.empty((0, inner.n_obj))
        self.G = np.empty((0, inner.n_ieq_constr))
        self.snapshots: list[tuple[int, np.ndarray]] = []
        self.batches: list[tuple[float, float, int]] = []
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._next = 0

    @property
    def eval_seconds(self) -> float:
        return float(sum(b[1] for b in self.batches))

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        start = time.perf_counter()
        res = self.inner.evaluate(x, return_as_dictionary=True)
        self.batches.append((start, time.perf_counter() - start, len(x)))
        f = np.asarray(res["F"], dtype=float)
        out["F"] = f
        g = np.asarray(res["G"], dtype=float) if self.n_ieq_constr else np.zeros((len(x), 0))
        if self.n_ieq_constr:
            out["G"] = g
        self.n_eval += len(x)
        self.last = (np.array(x, dtype=float), f.copy(), g.copy())
        feasible = (g <= 0).all(axis=1)
        self.n_feasible += int(feasible.sum())
        if feasible.any():
            xs = np.vstack([self.X, x[feasible]])
            fs = np.vstack([self.F, f[feasible]])
            gs = np.vstack([self.G, g[feasible]])
            keep = is_nondominated(fs)  # keeps the first of exact duplicates: older wins
            self.X, self.F, self.G = xs[keep], fs[keep], gs[keep]
        while self._next < len(self.checkpoints) and self.n_eval >= self.checkpoints[self._next]:
            self.snapshots.append((self.n_eval, self.F.copy()))
            self._next += 1


def checkpoint_schedule(pop: int, budget: int, count: int) -> np.ndarray:
    """Evaluation counts at which the archive is snapshot: geometric from one population to
    the budget (the last is always the budget), (≤ count,) increasing integers; after every
    generation (multiples of ``pop``, then the budget) when ``count`` is at least the number of
    generations, since a geometric schedule that dense would repeat generations and skip others."""
    if count <= 1 or budget <= pop:
        return np.array([budget], dtype=np.int64)
    if count >= budget // pop:
        return np.unique(np.r_[np.arange(pop, budget, pop), budget]).astype(np.int64)
    pts = np.unique(np.round(np.geomspace(pop, budget, count)).astype(np.int64))
    pts[-1] = budget
    return pts


def execute(
    key: str, config: RunConfig, threads: int | None = None, *, keep_algorithm: bool = False
) -> RunResult:
    """Run the cell described by ``config`` (see :func:`~benchmark.experiments.cells.resolve_cell`).

    Plug-ins are loaded first (this may run in a fresh worker process). ``keep_algorithm``
    returns the finished algorithm too (in-process use only). Exceptions are caught
    and returned as an ``"error"`` result with the traceback, so one failing run never stops
    a campaign.
    """
    started = time.time()
    wall = time.perf_counter()
    try:
        p_entry = plugins.resolve("problems", config.problem.name)
        plugins.resolve("algorithms", config.algorithm.name)
        for kind, part in (("problems", config.problem), ("algorithms", config.algorithm)):
            _check_same_code(kind, part.name, part.plugin)
        p_opts = dict(config.problem.options) | dict(config.execution)
        if (
            threads is not None
            and "threads" not in p_opts
            and "threads" in p_entry.execution_options
        ):
            p_opts["threads"] = threads
        inner = problems.get_problem(config.problem.name, **as_tuples(p_opts))
        alg = algorithms.create(config.algorithm.name, **as_tuples(dict(config.algorithm.options)))
        wrapped = ArchivingProblem(inner, np.asarray(config.checkpoints, dtype=np.int64))
        # BLAS single-threaded for the whole run: OpenBLAS's idle threads spin after every
        # call and take the cores from the threaded evaluator (measured: 11,200 -> 7,200
        # rollouts/s right after one matrix product); limiting only during an evaluation is
        # too late. It also keeps the run independent of the machine's core count.
        with threadpool_limits(limits=1, user_api="blas"):
            res = minimize(wrapped, alg, ("n_eval", config.budget), seed=config.run_seed)
        elapsed = time.perf_counter() - wall
        counts = {
            "evaluations": wrapped.n_eval,
            "feasible": wrapped.n_feasible,
            "feasible_fraction": wrapped.n_feasible / max(wrapped.n_eval, 1),
            "front_size": len(wrapped.F),
            "nonfinite": int(getattr(inner, "n_nonfinite", 0)),
        }
        return RunResult(
            key=key,
            config=config,
            status="ok",
            x=wrapped.X,
            f=wrapped.F,
            g=wrapped.G,
            snapshots=wrapped.snapshots,
            last_batch=wrapped.last,
            counts=counts,
            details={
                "evaluator_backend": getattr(_evaluator_of(inner), "backend", None),
                "evaluator_path": getattr(_evaluator_of(inner), "path", None),
                # what the algorithm actually used (MOEA/D and NSGA-III derive it from weights)
                "effective_pop_size": getattr(res.algorithm, "pop_size", None),
                "effective_archive_size": getattr(
                    getattr(res.algorithm, "config", None), "archive_size", None
                ),
            },
            timings={
                "wall_seconds": elapsed,
                "evaluation_seconds": wrapped.eval_seconds,
                "algorithm_seconds": elapsed - wrapped.eval_seconds,
            },
            started=started,
            finished=time.time(),
            reported_f=None if res.F is None else np.atleast_2d(np.asarray(res.F, dtype=float)),
            batches=wrapped.batches,
            algorithm=res.algorithm if keep_algorithm else None,
        )
    except Exception:
        return RunResult(
            key=key,
            config=config,
            status="error",
            error=traceback.format_exc(),
            timings={"wall_seconds": time.perf_counter() - wall},
            started=started,
            finished=time.time(),
        )


def _check_same_code(kind: str, name: str, planned: Mapping[str, Any] | None) -> None:
    """A plug-in must run the code the run was planned (and keyed) with."""
    if planned is None:
        return
    here = plugins.provenance(kind, name) or {}
    for fact in ("version", "source_sha256"):
        if here.get(fact) != planned.get(fact):
            raise RuntimeError(
                f"plug-in {name!r} differs from the code this run was planned with "
                f"({fact} {here.get(fact)!r} here, {planned.get(fact)!r} planned); run the "
                "experiment again so that its key follows the code"
            )


def _evaluator_of(problem: Problem) -> Any:
    """The batch evaluator a robot problem used (its backend and path are recorded); None for
    other problems."""
    return getattr(problem, "_evaluator", None)
