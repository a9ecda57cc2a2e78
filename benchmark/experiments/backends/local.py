"""The local-processes backend (``bench run --jobs N``, N > 1): a pool of N worker processes
that belongs to the campaign (:class:`~.workers.WorkerPool`).

Each worker is a fresh interpreter with a pipe of its own and one run at a time, so a worker
that dies (a crash, the OOM killer, a ``kill -9``, even part-way through sending its result)
fails exactly the cell it held, at once, and is replaced; no other run waits on it. Ending the
campaign kills the workers and waits only for them to be gone (a second or two at most),
whatever state they are in. Starting 2–8 interpreters costs about a second per campaign,
small against runs of seconds to hours.

Why a pool per campaign and not a process-wide one: abandoning a campaign kills its workers,
which must never be someone else's.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from ..runner import execute
from .workers import WorkerDied, WorkerPool

if TYPE_CHECKING:
    from ..cells import Cell


class LocalProcesses:
    """``jobs`` worker processes on this machine; robot evaluations use one thread each (the
    cores are shared by the processes)."""

    #: a failure names its own cell (one run per worker): nothing else needs re-running
    isolated = True

    def __init__(self, jobs: int) -> None:
        if jobs < 1:
            raise ValueError(f"jobs={jobs} must be at least 1")
        self.capacity = jobs
        self.pool = WorkerPool(jobs)
        self._ended = False

    def submit(self, cell: Cell) -> Any:
        return self.pool.submit(execute, cell.key, cell.config, 1, label=f"cell {cell.key}")

    def wait_any(self, futures: Sequence[Any]) -> list[Any]:
        return self.pool.wait_any(futures)

    def retry_after(self, exc: BaseException) -> bool:
        return isinstance(exc, WorkerDied)

    def abandon(self, futures: Sequence[Any]) -> None:
        # the workers never write to the store (the parent stores what they return), so
        # ending them mid-run loses nothing but the runs in flight
        self._end(kill=True)

    def close(self) -> None:
        self._end(kill=False)  # every run has returned: the workers stop when told

    def _end(self, kill: bool) -> None:
        if not self._ended:
            self._ended = True
            self.pool.shutdown(kill=kill)
