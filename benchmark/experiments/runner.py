"""One run of one algorithm on one problem with one seed, and what it produces.

The problem is wrapped in :class:`ArchivingProblem`, which sees every evaluation, so the
run's output has archive semantics (as in COCO): the feasible non-dominated set of *all*
solutions the run evaluated, whatever the algorithm reports, plus snapshots of that archive
at fixed evaluation counts for anytime curves. Nothing here writes files; the caller stores
the :class:`RunResult` (see :mod:`benchmark.store`).
"""

from __future__ import annotations

import sys
import time
import traceback
from collections.abc import Mapping
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.algorithm import Algorithm
from pymoo.core.problem import Problem, default_shape
from pymoo.core.result import Result
from pymoo.optimize import minimize
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from threadpoolctl import threadpool_limits

import algorithms
import problems
from algorithms.core.options import check_int
from algorithms.core.registry import WARM_UP

from .. import plugins
from ..store import RunConfig, RunResult, as_tuples
from .archive_log import ArchiveLog


class ArchivingProblem(Problem):
    """Delegates to ``inner`` and keeps the feasible non-dominated archive of every evaluation.

    Attributes after a run: ``n_eval``, ``n_feasible``, the archive ``X`` (k, n_var), ``F``
    (k, n_obj), ``G`` (k, n_constr), ``snapshots``: a list of (n_eval, F copy) taken at the
    first batch that reaches each count of ``checkpoints``, ``log``: the
    :class:`~.archive_log.ArchiveLog` of every point that entered the archive, ``batches``:
    (start in ``time.perf_counter`` seconds, evaluation seconds, rows) of every ``evaluate``
    call, ``batch_ends``: the ``time.perf_counter`` at the end of each of those calls,
    ``harness``: the seconds this wrapper spent on each of those calls outside the
    evaluation (its pymoo interface, the archive, the snapshots), and ``last``: (X, F, G) of
    the last batch, feasible or not (for a swarm: its final particles). ``eval_seconds`` and
    ``harness_seconds`` are the sums over the batches.

    The archive's rows are in order of evaluation and an exact duplicate never enters it, so
    among equal points the first evaluated one is kept (as ``is_nondominated`` of the whole
    history in order would keep it).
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
        self._X = np.empty((0, inner.n_var))
        self._F = np.empty((0, inner.n_obj))
        self._G = np.empty((0, inner.n_ieq_constr))
        #: feasible rows evaluated since the archive was last brought up to date
        self._pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self.log = ArchiveLog(inner.n_var, inner.n_obj, inner.n_ieq_constr)
        self._n_pending = 0
        self.snapshots: list[tuple[int, np.ndarray]] = []
        self.batches: list[tuple[float, float, int]] = []
        self.batch_ends: list[float] = []
        self.harness: list[float] = []
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._next = 0
        self._inside = 0.0  # seconds of the last _evaluate, so evaluate can add its own
        #: ``time.perf_counter`` when the optimiser started (set by :func:`run_algorithm`)
        self.started: float | None = None
        #: the run's :class:`RunLimits`, which limit ended it and its clock (set by
        #: :func:`run_algorithm`)
        self.limits: RunLimits | None = None
        # a NaN breaks the transitivity that lets batches be merged together
        self._has_nan = False

    @property
    def X(self) -> np.ndarray:
        self._flush()
        return self._X

    @property
    def F(self) -> np.ndarray:
        self._flush()
        return self._F

    @property
    def G(self) -> np.ndarray:
        self._flush()
        return self._G

    @property
    def eval_seconds(self) -> float:
        return float(sum(b[1] for b in self.batches))

    @property
    def harness_seconds(self) -> float:
        return float(sum(self.harness))

    def evaluate(
        self,
        X: Any,
        *args: Any,
        return_values_of: list[str] | None = None,
        return_as_dictionary: bool = False,
        **kwargs: Any,
    ) -> Any:
        """pymoo's ``Problem.evaluate`` contract without a second pass of its machinery: the
        inner problem's own ``evaluate`` already converted, shaped and checked F and G, so a
        2-D array of decisions goes straight to :meth:`_evaluate`; anything else (one
        decision vector, a list, objects) takes pymoo's general path."""
        entered = time.perf_counter()
        n_batches = len(self.batches)
        if not (isinstance(X, np.ndarray) and X.ndim == 2 and X.dtype != object):
            result = super().evaluate(
                X,
                *args,
                return_values_of=return_values_of,
                return_as_dictionary=return_as_dictionary,
                **kwargs,
            )
        else:
            names = return_values_of
            if names is None:
                names = ["F", "G"] if self.n_ieq_constr else ["F"]
            out: dict[str, Any] = {}
            self._evaluate(X, out)
            missing = [name for name in names if name not in out]
            if missing:  # pymoo's answer for a value the problem does not define
                shape = default_shape(self, len(X))
                for name in missing:
                    out[name] = np.full(shape.get(name, len(X)), np.inf)
            if return_as_dictionary:
                result = out
            elif len(names) == 1:
                result = out[names[0]]
            else:
                result = tuple(out[name] for name in names)
        if len(self.batches) > n_batches:
            left = time.perf_counter()
            self.harness[-1] += left - entered - self._inside
            self.batch_ends[-1] = left
        return result

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        start = time.perf_counter()
        res = self.inner.evaluate(x, return_as_dictionary=True)
        evaluated = time.perf_counter()
        n = len(x)
        f = np.asarray(res["F"], dtype=float).reshape(n, self.n_obj)
        out["F"] = f
        if self.n_ieq_constr:
            g = np.asarray(res["G"], dtype=float).reshape(n, self.n_ieq_constr)
            out["G"] = g
        else:
            g = np.zeros((n, 0))
        x = np.asarray(x, dtype=float)
        first = self.n_eval + 1  # the 1-based index of the batch's first evaluation
        self.n_eval += n
        # copies: the algorithm owns x and may change it, and it gets f and g themselves
        self.last = (x.copy(), f.copy(), g.copy())
        feasible = (g <= 0).all(axis=1)
        n_feasible = int(np.count_nonzero(feasible))
        self.n_feasible += n_feasible
        if n_feasible:
            self._merge(x, f, g, np.flatnonzero(feasible), first)
        while self._next < len(self.checkpoints) and self.n_eval >= self.checkpoints[self._next]:
            self.snapshots.append((self.n_eval, self.F.copy()))
            self._next += 1
        done = time.perf_counter()
        self.batches.append((start, evaluated - start, n))
        self.harness.append(done - evaluated)
        self.batch_ends.append(done)
        self._inside = done - start

    # --- the CasADi graph seam (algorithms.gradient) ---------------------------------------
    # properties, not methods: when the inner problem has no graph, reading them raises
    # AttributeError, so ``hasattr``/``getattr(..., None)`` say "no graph" for the wrapper too
    @property
    def casadi_function(self) -> Any:
        """The inner problem's ``casadi_function`` (AttributeError when it has none)."""
        return self._forwarded("casadi_function")

    @property
    def casadi_jacobian(self) -> Any:
        """The inner problem's ``casadi_jacobian`` (AttributeError when it has none)."""
        return self._forwarded("casadi_jacobian")

    def _forwarded(self, name: str) -> Any:
        method = getattr(self.inner, name, None)
        if not callable(method):
            raise AttributeError(f"problem {type(self.inner).__name__} has no {name}()")
        return method

    def charge_evaluations(self, n: int, seconds: float) -> None:
        """Count ``n`` function-evaluation equivalents that evaluated no point (a derivative
        evaluation of ``algorithms.gradient``), taking ``seconds``: they advance ``n_eval``,
        the snapshots and the archive log's ``entered`` indices like evaluations, and enter
        the batch log as a batch of ``n`` rows (so batches.parquet's ``n_eval`` agrees)."""
        n = check_int("n", n, remedy="a count of evaluation equivalents")
        start = time.perf_counter()
        self.n_eval += int(n)
        while self._next < len(self.checkpoints) and self.n_eval >= self.checkpoints[self._next]:
            self.snapshots.append((self.n_eval, self.F.copy()))
            self._next += 1
        done = time.perf_counter()
        self.batches.append((start - float(seconds), float(seconds), int(n)))
        self.harness.append(done - start)
        self.batch_ends.append(done)

    def _merge(
        self, x: np.ndarray, f: np.ndarray, g: np.ndarray, rows: np.ndarray, first: int
    ) -> None:
        """Queue the feasible ``rows`` of a batch for the archive; the archive is brought up
        to date when read (a snapshot, the end of the run) or when the queue is long.

        Filtering the archive followed by several batches at once gives what filtering it
        after each batch gives, rows and order: a point dropped earlier is dominated by, or
        equal to, a point kept (dominance is transitive), so it never changes which later
        points survive. One sort over many batches costs a fraction of one per batch. A NaN
        objective breaks that argument, so from the first NaN on every batch is merged on
        its own, as before. ``first`` is the evaluation index of the batch's row 0 (the log's
        ``entered``)."""
        fb = f[rows]
        if not self._has_nan and np.isnan(fb).any():
            self._flush()
            self._has_nan = True
        self._pending.append((x[rows], fb, g[rows], first + rows.astype(np.int64)))
        self._n_pending += len(rows)
        if self._has_nan or self._n_pending >= _PENDING_ROWS:
            self._flush()

    def _flush(self) -> None:
        """The archive followed by the queued rows, filtered: the non-dominated rows, the
        first of exact duplicates kept (older wins)."""
        if not self._pending:
            return
        xs, fs, gs, ids = zip(*self._pending, strict=True)
        self._pending.clear()
        self._n_pending = 0
        # the log takes the queue at once too: its cost per call is mostly fixed
        self.log.add(
            np.concatenate(xs), np.concatenate(fs), np.concatenate(gs), np.concatenate(ids)
        )
        k = len(self._F)
        f = np.concatenate([self._F, *fs])
        keep = is_nondominated(f)
        new, old = keep[k:], keep[:k]
        if old.all():  # the common case: only the queued rows need indexing
            if not new.any():
                return
            self._X = np.concatenate([self._X, np.concatenate(xs)[new]])
            self._G = np.concatenate([self._G, np.concatenate(gs)[new]])
        else:
            self._X = np.concatenate([self._X, *xs])[keep]
            self._G = np.concatenate([self._G, *gs])[keep]
        self._F = f[keep]


#: queued feasible rows that bring the archive up to date: past a few thousand rows, one
#: sort costs about what sorting them in smaller groups would, and the queue stays small
_PENDING_ROWS = 2048


class RunLimits(MaximumFunctionCallTermination):
    """pymoo's termination of a run: ``budget`` evaluations, and with ``seconds`` also the
    run's own clock, checked where pymoo checks termination (after each generation), so a
    run stops at its first generation boundary past ``seconds``.

    The clock is the seconds since the optimiser started minus the harness's (the archive
    and its snapshots: trajbench's bookkeeping, not the optimiser's work): what the
    optimiser itself and its evaluations took. A subclass of pymoo's evaluation termination,
    so the optimisers that plan with the budget (exact last batches, mopso's inertia over
    its flights) see it as the cap.
    """

    def __init__(self, budget: int, seconds: float | None, wrapped: ArchivingProblem) -> None:
        super().__init__(budget)
        self.seconds = seconds
        self.wrapped = wrapped
        #: the clock when it first passed ``seconds`` (None while it has not), and at the
        #: generation boundary before that one (0.0: the optimiser's start)
        self.timed_out_at: float | None = None
        self.boundary_before: float = 0.0
        self._last_check = 0.0
        #: set by :meth:`finish`: which limit ended the run, and its clock where it stopped
        self.stopped: str | None = None
        self.clock_at_stop: float | None = None

    def clock(self) -> float:
        """The run's own seconds so far (0 before it starts)."""
        start = self.wrapped.started
        if start is None:
            return 0.0
        return time.perf_counter() - start - self.wrapped.harness_seconds

    def _update(self, algorithm: Any) -> float:
        by_evaluations = float(super()._update(algorithm))
        if self.seconds is None:
            return by_evaluations
        clock = self.clock()
        if clock >= self.seconds and self.timed_out_at is None:
            self.timed_out_at, self.boundary_before = clock, self._last_check
        self._last_check = clock
        return max(by_evaluations, clock / self.seconds)

    def finish(self, n_eval: int) -> None:
        """Record, as the run ends after ``n_eval`` evaluations, which limit ended it
        (``"evaluations"``: the budget was spent; ``"time"``: the clock passed ``seconds`` at a
        generation boundary; ``"optimiser"``: it ended on its own) and the clock where it
        stopped (past it come the archive's last merges: harness time)."""
        if n_eval >= int(self.n_max_evals):
            self.stopped = "evaluations"
        else:
            self.stopped = "time" if self.timed_out_at is not None else "optimiser"
        self.clock_at_stop = self.timed_out_at if self.timed_out_at is not None else self.clock()

    def details(self) -> dict[str, Any]:
        """What the run's record says of its limits (``details`` of :func:`run_result`)."""
        timed_out = self.timed_out_at is not None
        return {
            # which limit ended the run: "evaluations", "time" or "optimiser" (its own end)
            "stopped_by": self.stopped,
            "time_budget": self.seconds,
            # the run's own clock when it stopped: optimiser and evaluations, no harness
            "clock_seconds": self.clock_at_stop,
            # the clock at the boundary before the time ran out: the run stopped at the first
            # boundary past its time budget iff clock_before < time_budget <= clock_seconds
            "clock_before": self.boundary_before if timed_out else None,
        }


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
    """The algorithm's optional ``run_report()``: a JSON-ready dict about its finished run."""
    report = getattr(algorithm, "run_report", None)
    return dict(report()) if callable(report) else None


def prepare_algorithm(algorithm: Algorithm, problem: Problem) -> None:
    """Let ``algorithm`` build what it needs of ``problem`` before the run is timed: an
    optional ``prepare(problem)`` method (``ipopt-ms`` compiles the problem's Jacobian there).
    Called in the set-up phase, so a one-off compile is set-up time, as the evaluator's is,
    never optimiser time or part of the batch log's clock."""
    prepare = getattr(algorithm, "prepare", None)
    if callable(prepare):
        prepare(problem)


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
            "evaluator_backend": getattr(_evaluator_of(inner), "backend", None),
            "evaluator_path": getattr(_evaluator_of(inner), "path", None),
            # what the algorithm actually used (MOEA/D and NSGA-III derive it from weights)
            "effective_pop_size": getattr(res.algorithm, "pop_size", None),
            "effective_archive_size": getattr(
                getattr(res.algorithm, "config", None), "archive_size", None
            ),
            "implementation": getattr(res.algorithm, "implementation", "pymoo"),
            # what an algorithm says of its own run (ipopt-ms: its solves' outcomes), or None
            "report": _report_of(res.algorithm),
            "evaluator_signature": _signature_of(inner),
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


def batch_log(wrapped: ArchivingProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per ``evaluate`` call of the run: the cumulative evaluations (int64), evaluation
    seconds, and seconds since the optimiser started at the call's end, (b,) each."""
    rows = np.array([b[2] for b in wrapped.batches], dtype=np.int64)
    seconds = np.array([b[1] for b in wrapped.batches], dtype=float)
    origin = (
        wrapped.started
        if wrapped.started is not None
        else (wrapped.batches[0][0] if wrapped.batches else 0.0)
    )
    ends = np.array(wrapped.batch_ends, dtype=float) - origin
    return np.cumsum(rows), np.cumsum(seconds), ends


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
    (``problems.planning.toolchain.build_counts()``: ``{"compiled": C, "loaded": L}``); empty
    when no robot problem was built here (the toolchain is not even imported) or the toolchain
    does not count."""
    toolchain = sys.modules.get("problems.planning.toolchain")
    counts = getattr(toolchain, "build_counts", None)
    if counts is None:
        return {}
    return {str(k): int(v) for k, v in dict(counts()).items()}


def _difference(after: Mapping[str, int], before: Mapping[str, int]) -> dict[str, int]:
    return {k: int(v) - int(before.get(k, 0)) for k, v in after.items()}


def _signature_of(problem: Problem) -> str | None:
    """The robot problem's evaluator signature (equal for two problems that share a compiled
    library); ``None`` for other problems."""
    signature = getattr(problem, "evaluator_signature", None)
    return None if signature is None else str(signature)


def _evaluator_of(problem: Problem) -> Any:
    """The batch evaluator a robot problem used (its backend and path are recorded); None for
    other problems."""
    return getattr(problem, "_evaluator", None)
