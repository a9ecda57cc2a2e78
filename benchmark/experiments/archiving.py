"""The problem as a run sees it: :class:`ArchivingProblem` wraps the problem, sees every
evaluation and keeps the run's archive (the feasible non-dominated set of *all* solutions
evaluated, whatever the algorithm reports), its snapshots at fixed evaluation counts, the
archive log and the batch log; :class:`RunLimits` ends the run at its evaluation or time
budget."""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.problem import Problem, default_shape
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from algorithms.core.options import check_int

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
