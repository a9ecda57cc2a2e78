"""One run of one algorithm on one problem with one seed, and what it produces: the
problem and the algorithm built from the run's configuration, the set-up (warm-up, the
algorithm's ``prepare``), the run itself, and its :class:`~benchmark.store.RunResult`.

The problem is wrapped in :class:`~.archiving.ArchivingProblem`, which sees every
evaluation, so the run's output has archive semantics (as in COCO). Nothing here writes
files; the caller stores the result (see :mod:`benchmark.store`).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Mapping
from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.problem import Problem
from pymoo.core.result import Result
from pymoo.optimize import minimize
from threadpoolctl import threadpool_limits

import algorithms
import problems
from algorithms.core import hooks
from algorithms.core.registry import WARM_UP

from .. import plugins
from ..store import RunConfig, RunResult, as_tuples
from .archiving import ArchivingProblem, RunLimits, batch_log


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


def build_problem(config: RunConfig, threads: int | None = None) -> Problem:
    """The problem of ``config``, after loading plug-ins (this may run in a fresh worker
    process) and checking that they are the code the run was planned with; ``threads`` fills
    a robot problem's ``threads`` when the configuration leaves it out."""
    p_entry = plugins.resolve("problems", config.problem.name)
    plugins.resolve("algorithms", config.algorithm.name)
    for kind, part in (("problems", config.problem), ("algorithms", config.algorithm)):
        _check_same_code(kind, part.name, part.plugin)
    p_opts = dict(config.problem.options) | dict(config.execution)
    if threads is not None and "threads" not in p_opts and "threads" in p_entry.execution_options:
        p_opts["threads"] = threads
    return problems.get_problem(config.problem.name, **as_tuples(p_opts))


def build_algorithm(config: RunConfig, *, reference: bool = False) -> Algorithm:
    """A fresh algorithm of ``config``: the registry's implementation, or with ``reference``
    the pymoo flow it reproduces (:func:`algorithms.create_reference`)."""
    make = algorithms.create_reference if reference else algorithms.create
    return make(config.algorithm.name, **as_tuples(dict(config.algorithm.options)))


def _report_of(algorithm: Any) -> dict[str, Any] | None:
    """The algorithm's optional ``run_report()`` (:class:`~algorithms.core.hooks.Reports`): a
    JSON-ready dict about its finished run."""
    return dict(algorithm.run_report()) if isinstance(algorithm, hooks.Reports) else None


def prepare_algorithm(algorithm: Algorithm, problem: Problem) -> None:
    """Let ``algorithm`` build what it needs of ``problem`` before the run is timed: an
    optional ``prepare(problem)`` method (``ipopt-ms`` compiles the problem's Jacobian there).
    Called in the set-up phase, so a one-off compile is set-up time, as the evaluator's is,
    never optimiser time or part of the batch log's clock."""
    if isinstance(algorithm, hooks.Prepares):
        algorithm.prepare(problem)


#: (algorithm name, objectives, constraints) already run once in this process (:func:`warm_up`)
_WARM: set[tuple[str, int, int]] = set()


class _StandIn(Problem):
    """A cheap problem of the shape of another (its variables, bounds, objectives and
    constraints): what :func:`warm_up` runs an optimiser on."""

    def __init__(self, like: Problem) -> None:
        super().__init__(
            n_var=like.n_var, n_obj=like.n_obj, n_ieq_constr=like.n_ieq_constr,
            xl=like.xl, xu=like.xu,
        )  # fmt: skip

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        span = np.where(self.xu > self.xl, self.xu - self.xl, 1.0)
        u = (x - self.xl) / span
        out["F"] = np.column_stack(
            [u[:, k % u.shape[1]] + (u**2).sum(axis=1) / (k + 1) for k in range(self.n_obj)]
        )
        if self.n_ieq_constr:
            out["G"] = np.tile(u[:, :1] - 2.0, (1, self.n_ieq_constr))


def warm_up(config: RunConfig, problem: Problem) -> None:
    """Pay the one-time costs of a process before the run is timed: build (and compile)
    ``problem``'s evaluator, and run the optimiser of ``config`` once, for two generations on
    a stand-in of the problem's shape, so that what it compiles on first use (AGE-MOEA's
    numba functions) is ready. Once per optimiser and shape per process, for the optimisers
    tagged :data:`~algorithms.core.registry.WARM_UP` only: those that declare such a cost
    (AGE-MOEA among the built-ins). Any other's code, a plug-in's above all (it may count or
    log its calls), runs in its own runs and nowhere else. An optimiser that cannot run on
    the stand-in is skipped. The stand-in run has its own seed and nothing of it reaches the
    run."""
    if hasattr(type(problem), "evaluator"):
        _ = problem.evaluator  # built on first use otherwise: inside the run's clock
    shape = (config.algorithm.name, int(problem.n_obj), int(problem.n_ieq_constr))
    if shape in _WARM:
        return
    _WARM.add(shape)
    if WARM_UP not in getattr(plugins.resolve("algorithms", config.algorithm.name), "tags", ()):
        return
    try:
        algorithm = build_algorithm(config)
        pop = int(getattr(algorithm, "pop_size", None) or 20)
        with threadpool_limits(limits=1, user_api="blas"):
            minimize(_StandIn(problem), algorithm, ("n_eval", 2 * pop), seed=1)
    except Exception:  # not runnable away from its problem: its set-up covers it
        return


def run_algorithm(
    problem: Problem,
    algorithm: Algorithm,
    budget: int,
    seed: int,
    checkpoints: Any,
    time_budget: float | None = None,
) -> tuple[ArchivingProblem, Result]:
    """Run a built ``algorithm`` on a built ``problem`` for ``budget`` evaluations (and with
    ``time_budget`` until the first generation boundary past that many seconds of its own
    clock, :class:`RunLimits`) with pymoo seed ``seed``, archiving through
    :class:`ArchivingProblem` with snapshots at the evaluation counts ``checkpoints``; the
    wrapped problem (the run's archive and timings, ``limits`` among them) and pymoo's
    result. This is all a campaign's run does between set-up and storage."""
    wrapped = ArchivingProblem(problem, np.asarray(checkpoints, dtype=np.int64))
    limits = wrapped.limits = RunLimits(budget, time_budget, wrapped)
    # BLAS single-threaded for the whole run: OpenBLAS's idle threads spin after every
    # call and take the cores from the threaded evaluator (measured: 11,200 -> 7,200
    # rollouts/s right after one matrix product); limiting only during an evaluation is
    # too late. It also keeps the run independent of the machine's core count.
    with threadpool_limits(limits=1, user_api="blas"):
        wrapped.started = time.perf_counter()
        # not copied: it reads this run's clock, and tells afterwards which limit ended it
        res = minimize(wrapped, algorithm, limits, seed=seed, copy_termination=False)
        limits.finish(wrapped.n_eval)
    return wrapped, res


def run_result(
    key: str,
    config: RunConfig,
    wrapped: ArchivingProblem,
    res: Result,
    *,
    setup_seconds: float,
    run_seconds: float,
    started: float,
    keep_algorithm: bool = False,
    builds: Mapping[str, int] | None = None,
) -> RunResult:
    """The :class:`RunResult` of a finished run. Timings in seconds: ``wall_seconds`` =
    ``setup_seconds`` (building the problem and the algorithm) + ``evaluation_seconds`` (the
    inner problem's ``evaluate``) + ``harness_seconds`` (the archive, its snapshots and the
    wrapper's pymoo interface) + ``algorithm_seconds`` (everything else in ``minimize``)."""
    inner = wrapped.inner
    evaluation, harness = wrapped.eval_seconds, wrapped.harness_seconds
    counts = {
        "evaluations": wrapped.n_eval,
        "feasible": wrapped.n_feasible,
        "feasible_fraction": wrapped.n_feasible / max(wrapped.n_eval, 1),
        "front_size": len(wrapped.F),
        "nonfinite": int(getattr(inner, "n_nonfinite", 0)),
    }
    log = wrapped.log
    archive_log = None if log.broken else (log.entered, log.dominated, log.X, log.F, log.G)
    facts = _facts_of(inner)
    return RunResult(
        key=key,
        config=config,
        status="ok",
        x=wrapped.X,
        f=wrapped.F,
        g=wrapped.G,
        snapshots=wrapped.snapshots,
        last_batch=wrapped.last,
        archive_log=archive_log,
        batch_log=batch_log(wrapped),
        counts=counts,
        details={
            "evaluator_backend": facts.get("backend"),
            "evaluator_path": facts.get("path"),
            # what the algorithm actually used (MOEA/D and NSGA-III derive it from weights)
            "effective_pop_size": getattr(res.algorithm, "pop_size", None),
            "effective_archive_size": getattr(
                getattr(res.algorithm, "config", None), "archive_size", None
            ),
            "implementation": getattr(res.algorithm, "implementation", "pymoo"),
            # what an algorithm says of its own run (ipopt-ms: its solves' outcomes), or None
            "report": _report_of(res.algorithm),
            "evaluator_signature": facts.get("signature"),
            "builds": dict(builds) if builds else None,
            # "exact", or why the run has no archive log (then its runtimes are coarser)
            "archive_log": log.broken or "exact",
            **(wrapped.limits.details() if wrapped.limits is not None else {}),
        },
        timings={
            "wall_seconds": setup_seconds + run_seconds,
            "setup_seconds": setup_seconds,
            "evaluation_seconds": evaluation,
            "harness_seconds": harness,
            "algorithm_seconds": run_seconds - evaluation - harness,
        },
        started=started,
        finished=time.time(),
        reported_f=None if res.F is None else np.atleast_2d(np.asarray(res.F, dtype=float)),
        batches=wrapped.batches,
        algorithm=res.algorithm if keep_algorithm else None,
    )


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
    before = build_counts()
    try:
        inner = build_problem(config, threads)
        alg = build_algorithm(config)
        prepare_algorithm(alg, inner)
        warm_up(config, inner)
        built = time.perf_counter()
        wrapped, res = run_algorithm(
            inner, alg, config.budget, config.run_seed, config.checkpoints, config.time_budget
        )
        return run_result(
            key,
            config,
            wrapped,
            res,
            setup_seconds=built - wall,
            run_seconds=time.perf_counter() - built,
            started=started,
            keep_algorithm=keep_algorithm,
            builds=_difference(build_counts(), before),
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


def build_counts() -> dict[str, int]:
    """This process's compiled evaluator libraries and cache loads so far
    (:func:`problems.evaluator_builds`: ``{"compiled": C, "loaded": L}``)."""
    return {str(k): int(v) for k, v in problems.evaluator_builds().items()}


def _difference(after: Mapping[str, int], before: Mapping[str, int]) -> dict[str, int]:
    return {k: int(v) - int(before.get(k, 0)) for k, v in after.items()}


def _facts_of(problem: Problem) -> dict[str, Any]:
    """The problem's evaluator facts (:class:`~algorithms.core.hooks.EvaluatorFacts`: the
    compiled evaluator's signature, backend and path); empty for a problem without them."""
    return dict(problem.evaluator_facts()) if isinstance(problem, hooks.EvaluatorFacts) else {}
