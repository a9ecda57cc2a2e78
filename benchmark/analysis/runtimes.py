"""The hypervolume-gap trace of a run and its runtimes to COCO's targets (docs/runtimes.md).

A run's archive changes only at the evaluations recorded in its archive log (a row's
``entered``; a point is only ever dominated by one that enters at that evaluation), so the
gap of :mod:`.targets` is a step function of the evaluation count, known exactly at every
change. :class:`GapTrace` evaluates it lazily: the hypervolume of the archive after an event
is computed only when asked and kept.

Because the archive after ``e + 1`` evaluations weakly dominates the one after ``e``, the
archive's score (its hypervolume at the nadir, or minus its distance to the region
dominating the nadir while no point is inside: :func:`~benchmark.indicators.
normalised_hypervolume`) never decreases and the gap never increases. The first event reaching each of
many targets is therefore found by bisection over the events, shared between the targets:
:meth:`GapTrace.first_reaching` evaluates the middle event of a range only while some target
still crosses inside it, so a run costs about (distinct crossing events) × log2(events)
hypervolumes, not one per event (measured in docs/runtimes.md).

Runs stored before the archive log (store format ≤ 2) have only their checkpoints: the same
trace is built over the checkpoint archives, ``resolution = "checkpoints"``: a runtime is then
the first *checkpoint* at which the target is reached, an upper bound of the true one, and the
seconds are unknown (NaN).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import moocore
import numpy as np
import pandas as pd

from .. import indicators
from ..indicators import REF_POINT
from ..store import ALIVE, StoredRun
from .indicators import distance_to_dominating
from .targets import TARGETS, reference_hypervolume

__all__ = [
    "GapTrace",
    "ReferenceScale",
    "gap_trace",
    "run_length",
    "runtimes_table",
]


def _hypervolume(pts: np.ndarray) -> float:
    """Normalised hypervolume of ``pts`` (n, m) at ``REF_POINT``: moocore's exact one on the
    points inside the box (0 when none is; :class:`_Outside` scores those archives)."""
    inside = pts[(pts < REF_POINT).all(axis=1)]
    if not len(inside):
        return 0.0
    return float(moocore.hypervolume(inside, ref=np.full(pts.shape[1], REF_POINT)))


@dataclass(frozen=True)
class ReferenceScale:
    """What a gap needs of a reference set: the ``ideal`` and ``nadir`` points (each (m,),
    raw objective units) that normalise, and ``hv``, the normalised hypervolume of the
    reference itself."""

    ideal: np.ndarray
    nadir: np.ndarray
    hv: float

    @classmethod
    def of(cls, ref: Any) -> ReferenceScale:
        """From a :class:`~benchmark.analysis.report.ReferenceSet` (its ``hv`` when it has
        one, else computed from ``points``)."""
        hv = getattr(ref, "hv", None)
        if hv is None or not np.isfinite(hv):
            hv = reference_hypervolume(ref.points, ref.ideal, ref.nadir)
        return cls(np.asarray(ref.ideal, float), np.asarray(ref.nadir, float), float(hv))


def run_length(run: StoredRun) -> int:
    """The evaluations the run made (its record's counts; the configured budget for records
    without them)."""
    counts = run.record.get("counts") or {}
    value = counts.get("evaluations")
    return int(value) if value is not None else int(run.config.budget)


class GapTrace:
    """The hypervolume gap of one run's archive against evaluations.

    ``events`` (k,) are the evaluation counts at which the archive changes (strictly
    increasing; the first one is the first feasible evaluation), ``volume(i)`` returns the
    normalised hypervolume of the archive after ``events[i]``; ``seconds`` maps evaluation counts to
    seconds since the optimiser started (NaN when unknown). ``length`` is the run's number of
    evaluations, ``reference_hv`` the normalised hypervolume of the reference.
    """

    def __init__(
        self,
        events: np.ndarray,
        volume: Callable[[int], float],
        *,
        reference_hv: float,
        length: int,
        resolution: str,
        seconds: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        self.events = np.asarray(events, dtype=np.int64)
        self._volume = volume
        self.reference_hv = float(reference_hv)
        self.length = int(length)
        self.resolution = resolution
        self._seconds = seconds
        self._hv: dict[int, float] = {}
        #: the ``hv`` indicator of the run's final front, as the report computes it (set by
        #: :func:`prepared_traces`; ``None`` otherwise)
        self.final_hv: float | None = None

    # --- the step function ---------------------------------------------------------------
    @property
    def first_feasible(self) -> float:
        """The evaluation of the first feasible point (``inf`` when there is none)."""
        return float(self.events[0]) if len(self.events) else math.inf

    def hv_at_event(self, i: int) -> float:
        """Normalised hypervolume of the archive after ``events[i]`` (computed once)."""
        value = self._hv.get(i)
        if value is None:
            value = self._volume(i)
            self._hv[i] = value
        return value

    @property
    def evaluations_of_hv(self) -> int:
        """How many archive hypervolumes were computed so far (the cost measured)."""
        return len(self._hv)

    def gap(self, evaluations: Sequence[float] | np.ndarray) -> np.ndarray:
        """The gap after each of ``evaluations`` (any shape): ``reference_hv`` before the
        first feasible point; counts past the run's end see its final archive."""
        e = np.asarray(evaluations, dtype=float)
        index = np.searchsorted(self.events, e, side="right") - 1
        out = np.full(e.shape, self.reference_hv)
        for i in np.unique(index[index >= 0]):
            out[index == i] = self.reference_hv - self.hv_at_event(int(i))
        return out

    def seconds(self, evaluations: np.ndarray) -> np.ndarray:
        """Seconds since the optimiser started at the end of the batch holding each
        evaluation (``inf`` for ``inf``; NaN when the run recorded no batch times)."""
        e = np.asarray(evaluations, dtype=float)
        if self._seconds is None:
            return np.where(np.isinf(e), math.inf, math.nan)
        return self._seconds(e)

    def evaluations_by(self, seconds: Sequence[float] | np.ndarray) -> np.ndarray:
        """The evaluations finished by each of ``seconds`` since the optimiser started (the
        cumulative count of the last batch that ended by then; 0 before the first; the run's
        length for ``inf``; NaN for all when the run recorded no batch times)."""
        t = np.asarray(seconds, dtype=float)
        times = getattr(self._seconds, "evaluations_by", None)
        if times is None:
            return np.full(t.shape, math.nan)
        return np.where(np.isinf(t), float(self.length), times(t))

    def curve(self) -> pd.DataFrame:
        """The whole step function: one row per change of the archive, ``evaluations`` and
        the ``gap`` from there on (a hypervolume per change: for one run's figure, not for
        aggregates)."""
        gaps = [self.reference_hv - self.hv_at_event(i) for i in range(len(self.events))]
        return pd.DataFrame({"evaluations": self.events, "gap": np.asarray(gaps, dtype=float)})

    # --- runtimes -------------------------------------------------------------------------
    def first_reaching(self, targets: Sequence[float] | np.ndarray = TARGETS) -> np.ndarray:
        """Per target, the first evaluation count whose gap is at most the target (float;
        ``inf`` when never reached within the run). No target is reached before the first
        feasible point."""
        targets = np.asarray(targets, dtype=float)
        out = np.full(targets.shape, math.inf)
        k = len(self.events)
        if k == 0:
            return out
        need = self.reference_hv - targets  # reached at event i iff hv(i) >= need
        last = self.hv_at_event(k - 1)
        todo = np.flatnonzero(need <= last)
        # bisect every pending target over (lo, hi]: hv(lo) < need <= hv(hi); a range is split
        # only while some target crosses inside it
        stack: list[tuple[int, int, np.ndarray, bool]] = [(-1, k - 1, todo, True)]
        while stack:
            lo, hi, idx, guess = stack.pop()
            if not len(idx):
                continue
            if hi - lo == 1:
                out[idx] = self.events[hi]
                continue
            mid = self._split(lo, hi, need[idx]) if guess else (lo + hi) // 2
            h = self.hv_at_event(mid)
            left = need[idx] <= h
            # alternate a guessed split with a halving one: at most twice bisection's steps
            stack.append((lo, mid, idx[left], not guess))
            stack.append((mid, hi, idx[~left], not guess))
        return out

    def _split(self, lo: int, hi: int, need: np.ndarray) -> int:
        """Where the middle pending threshold would cross if the hypervolume grew linearly
        between the known ends of (lo, hi] (an interpolation search step)."""
        h_lo = self.hv_at_event(lo) if lo >= 0 else 0.0
        h_hi = self.hv_at_event(hi)
        target = float(np.median(need))
        frac = (target - h_lo) / (h_hi - h_lo) if h_hi > h_lo else 0.5
        return int(min(hi - 1, max(lo + 1, round(lo + frac * (hi - lo)))))


def gap_trace(run: StoredRun, scale: ReferenceScale) -> GapTrace:
    """The :class:`GapTrace` of ``run`` against the reference ``scale``: from its archive log
    (``resolution="log"``) when the run has one, else from its checkpoints
    (``"checkpoints"``)."""
    arrays = run.archive_arrays() if hasattr(run, "archive_arrays") else _arrays_of(run)
    if arrays is not None:
        return _log_trace(run, arrays, scale)
    return _checkpoint_trace(run, scale)


def _arrays_of(run: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(entered, dominated, F) of an object with an ``archive_log`` frame (a run built in
    memory), or None."""
    log = getattr(run, "archive_log", None)
    if log is None:
        return None
    return (
        log["entered"].to_numpy(dtype=np.int64),
        log["dominated"].to_numpy(dtype=np.int64),
        log[_fcols(log)].to_numpy(dtype=float),
    )


def _fcols(frame: pd.DataFrame) -> list[str]:
    return sorted(
        (c for c in frame.columns if c[:1] == "f" and c[1:].isdigit()), key=lambda c: int(c[1:])
    )


def _log_trace(
    run: StoredRun, arrays: tuple[np.ndarray, np.ndarray, np.ndarray], scale: ReferenceScale
) -> GapTrace:
    entered, dominated, raw = arrays
    f = indicators.normalize(raw, scale.ideal, scale.nadir)
    # a point outside the hypervolume's box never adds volume: leave it out of every archive
    # (which points it dominated is already recorded in the log); until a point is inside,
    # the archive scores minus its distance to the box (_Outside)
    inside: np.ndarray = np.asarray((f < REF_POINT).all(axis=1))
    distance = distance_to_dominating(f, np.full(f.shape[1], REF_POINT))
    entered_all = entered
    # where the archive changes: a point enters (or, in a log written otherwise, leaves)
    events = np.unique(np.r_[entered, dominated[dominated >= 0]])
    entered, f = entered[inside], f[inside]
    dominated = np.where(dominated[inside] < 0, np.iinfo(np.int64).max, dominated[inside])

    volume: Callable[[int], float]
    if f.shape[1] == 2:
        volume = _SweepVolume(events, entered, dominated, f)
    else:
        volume = _LogVolume(events, entered, dominated, f)
    return GapTrace(
        events,
        _Outside(entered_all, inside, distance, events, volume),
        reference_hv=scale.hv,
        length=run_length(run),
        resolution="log",
        seconds=_seconds_of(run),
    )


def _seconds_of(run: Any) -> Callable[[np.ndarray], np.ndarray] | None:
    if hasattr(run, "batch_times"):
        times = run.batch_times()
        return None if times is None or not len(times[0]) else _BatchSeconds(*times)
    return _batch_seconds(getattr(run, "batches", None))


class _Outside:
    """COCO's score of an archive with no point inside the box: minus the smallest distance
    of its points to the region dominating the nadir.

    The log's rows are in the order they entered. A point that leaves the archive was
    dominated by one that entered, which is at least as close to the region and inside if it
    was; so the archive after evaluation ``e`` has a point inside iff a row entered by ``e``
    is, and its smallest distance is the running minimum over the rows entered by then.
    """

    def __init__(
        self,
        entered: np.ndarray,
        inside: np.ndarray,
        distance: np.ndarray,
        events: np.ndarray,
        volume: Callable[[int], float],
    ) -> None:
        self.entered, self.events, self.volume = entered, events, volume
        self.any_inside = np.cumsum(inside) > 0
        self.closest = np.minimum.accumulate(distance) if len(distance) else distance

    def __call__(self, i: int) -> float:
        """The score of the archive after ``events[i]`` (an event is a row entering, so
        at least one row has entered by then)."""
        n = int(np.searchsorted(self.entered, self.events[i], side="right"))
        return self.volume(i) if self.any_inside[n - 1] else -float(self.closest[n - 1])


class _LogVolume:
    """The hypervolume of the archive after ``events[i]``, from the log's rows (entered in
    order, ``dominated`` the evaluation that removed each, int max when never)."""

    def __init__(
        self, events: np.ndarray, entered: np.ndarray, dominated: np.ndarray, f: np.ndarray
    ) -> None:
        self.events, self.entered, self.dominated, self.f = events, entered, dominated, f

    def __call__(self, i: int) -> float:
        e = self.events[i]
        n = int(np.searchsorted(self.entered, e, side="right"))
        return _hypervolume(self.f[:n][self.dominated[:n] > e])


class _SweepVolume:
    """The two-objective hypervolume of the archive after an event without sorting per
    call: the log's rows are sorted by f0 once, and a non-dominated set in that order has
    f1 decreasing, so its volume is Σ (next f0 − f0) · (REF_POINT − f1)."""

    def __init__(
        self, events: np.ndarray, entered: np.ndarray, dominated: np.ndarray, f: np.ndarray
    ) -> None:
        order = np.lexsort((f[:, 1], f[:, 0]))
        self.events = events
        self.x, self.y = f[order, 0], f[order, 1]
        self.born, self.gone = entered[order], dominated[order]

    def __call__(self, i: int) -> float:
        e = self.events[i]
        alive = (self.born <= e) & (self.gone > e)
        xs, ys = self.x[alive], self.y[alive]
        if not len(xs):
            return 0.0
        widths = np.diff(xs, append=REF_POINT)
        return float(np.dot(widths, REF_POINT - ys))


class _ArchivesVolume:
    """The hypervolume of the i-th of a list of normalised archives (checkpoint traces)."""

    def __init__(self, archives: list[np.ndarray]) -> None:
        self.archives = archives

    def __call__(self, i: int) -> float:
        return indicators.normalised_hypervolume(self.archives[i])


def _batch_seconds(batches: pd.DataFrame | None) -> Callable[[np.ndarray], np.ndarray] | None:
    if batches is None or not len(batches):
        return None
    return _BatchSeconds(
        batches["n_eval"].to_numpy(dtype=float), batches["elapsed_seconds"].to_numpy(dtype=float)
    )


class _BatchSeconds:
    """Seconds since the optimiser started at the end of the batch holding each evaluation."""

    def __init__(self, n_eval: np.ndarray, elapsed: np.ndarray) -> None:
        self.n_eval, self.elapsed = n_eval, elapsed

    def __call__(self, e: np.ndarray) -> np.ndarray:
        index = np.searchsorted(self.n_eval, e, side="left")  # first batch ending at or after e
        inside = np.isfinite(e) & (index < len(self.n_eval))
        out = np.where(np.isinf(e), math.inf, math.nan)
        out[inside] = self.elapsed[index[inside]]
        return out

    def evaluations_by(self, t: np.ndarray) -> np.ndarray:
        """The cumulative evaluations of the last batch ended by each of ``t`` (0 before the
        first batch ends); ``elapsed`` is non-decreasing, so this is a search."""
        index = np.searchsorted(self.elapsed, t, side="right") - 1
        return np.where(index >= 0, self.n_eval[np.maximum(index, 0)], 0.0)


def _checkpoint_trace(run: StoredRun, scale: ReferenceScale) -> GapTrace:
    ck = run.checkpoints
    fcols = _fcols(ck)
    archives: list[np.ndarray] = []
    events: list[int] = []
    for (_, n_eval), block in ck.groupby(["checkpoint", "n_eval"], sort=True):
        f = block[fcols].to_numpy(dtype=float)
        f = f[~np.isnan(f).any(axis=1)]
        if len(f) or archives:  # the archive is never empty again once a point is feasible
            norm = indicators.normalize(f, scale.ideal, scale.nadir)
            if events and int(n_eval) == events[-1]:  # the same count twice: the later wins
                archives[-1] = norm
                continue
            events.append(int(n_eval))
            archives.append(norm)
    return GapTrace(
        np.asarray(events, dtype=np.int64),
        _ArchivesVolume(archives),
        reference_hv=scale.hv,
        length=run_length(run),
        resolution="checkpoints",
        seconds=_seconds_of(run),
    )


def runtimes_table(
    traces: Sequence[tuple[dict[str, Any], GapTrace]], targets: np.ndarray = TARGETS
) -> pd.DataFrame:
    """One row per (run, target): the run's identifying columns (``problem``, ``algorithm``,
    ``seed``, ``key``... from each pair's dict), then ``target``, ``evaluations`` (first
    evaluation reaching it, ``inf`` if never), ``seconds`` (``inf`` if never, NaN when not
    measured), ``length`` (the run's evaluations) and ``resolution``."""
    targets = np.asarray(targets, dtype=float)
    k = len(targets)
    columns: dict[str, list[Any]] = {}
    hits, seconds, lengths, resolutions = [], [], [], []
    for ident, trace in traces:  # one frame at the end: a frame per run costs more than its trace
        for name, value in ident.items():
            columns.setdefault(name, []).extend([value] * k)
        h = trace.first_reaching(targets)
        hits.append(h)
        seconds.append(trace.seconds(h))
        lengths.append(np.full(k, trace.length, dtype=np.int64))
        resolutions += [trace.resolution] * k
    n = len(hits)
    return pd.DataFrame(
        {
            **columns,
            "target": np.tile(targets, n),
            "evaluations": np.concatenate(hits) if n else np.empty(0),
            "seconds": np.concatenate(seconds) if n else np.empty(0),
            "length": np.concatenate(lengths) if n else np.empty(0, dtype=np.int64),
            "resolution": resolutions,
        }
    )


# --- many runs at once ------------------------------------------------------------------------


@dataclass(frozen=True)
class TraceJob:
    """What a worker process needs to build one run's trace: the run as stored (``key``,
    ``record``, ``folder``), its reference ``scale``, and the ``targets`` and ``budgets``
    (evaluation counts) whose answers it computes before returning."""

    key: str
    record: dict[str, Any]
    folder: str
    scale: ReferenceScale
    targets: np.ndarray
    budgets: tuple[int, ...]


class _Rebuild:
    """A trace's volume function that was left in the worker: rebuilt from the stored run
    the first time a hypervolume not computed there is asked for."""

    def __init__(self, job: TraceJob) -> None:
        self.job = job
        self._volume: Callable[[int], float] | None = None

    def __call__(self, i: int) -> float:
        if self._volume is None:
            self._volume = _build(self.job)._volume
        return self._volume(i)


def _build(job: TraceJob) -> GapTrace:
    return gap_trace(StoredRun(job.key, job.record, folder=Path(job.folder)), job.scale)


def _final_hv(run: StoredRun, scale: ReferenceScale) -> float:
    """The normalised hypervolume of the run's front, by the report's own arithmetic (the
    front normalised by the reference's ideal and nadir, :func:`~benchmark.indicators.
    normalised_hypervolume`): from the log's final rows, which are the front row for row, or
    from the front of a run without a log."""
    arrays = run.archive_arrays()
    if arrays is not None:
        f = arrays[2][arrays[1] == ALIVE]
    else:
        f = run.objectives()
    fn = indicators.normalize(f, scale.ideal, scale.nadir) if len(f) else f
    return indicators.normalised_hypervolume(fn)


def _prepare(jobs: Sequence[TraceJob], detach: bool = True) -> list[GapTrace]:
    """Each job's trace with its targets' and budgets' hypervolumes computed; ``detach``:
    the volume function (holding the log's points) replaced by a :class:`_Rebuild`, so that
    what goes back to the parent process is the events, the hypervolumes and the batch
    times only."""
    out = []
    for job in jobs:
        run = StoredRun(job.key, job.record, folder=Path(job.folder))
        trace = gap_trace(run, job.scale)
        trace.first_reaching(job.targets)
        trace.gap(np.asarray(job.budgets, dtype=float))
        trace.final_hv = _final_hv(run, job.scale)
        if detach:
            trace._volume = _Rebuild(job)
        out.append(trace)
    return out


#: fewer runs than this are traced in the calling process (a worker pool costs ~1 s to start)
PARALLEL_MIN_RUNS = 200


def prepared_traces(jobs: Sequence[TraceJob], workers: int | None = None) -> list[GapTrace]:
    """The traces of ``jobs`` (in order), each with the hypervolumes its targets and budgets
    need already computed: in ``workers`` processes (default: the CPUs this process may
    use) when there are at least :data:`PARALLEL_MIN_RUNS` jobs, else here. The values do
    not depend on where they were computed."""
    import os

    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1
    if workers <= 1 or len(jobs) < PARALLEL_MIN_RUNS:
        return _prepare(jobs, detach=False)
    from loky import get_reusable_executor

    size = max(1, min(64, len(jobs) // (4 * workers)))
    chunks = [list(jobs[i : i + size]) for i in range(0, len(jobs), size)]
    executor = get_reusable_executor(max_workers=workers)
    return [trace for part in executor.map(_prepare, chunks) for trace in part]
