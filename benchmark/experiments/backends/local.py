"""The local-processes backend (``bench run --jobs N``, N > 1): a loky executor per campaign.

Why loky: it is made for this (joblib's executor). It detects a worker that dies under a run
(a crash, the OOM killer, a ``kill -9``) and fails that worker's futures with
:class:`loky.process_executor.TerminatedWorkerError` instead of hanging, refuses further
submissions with the same error, and its ``shutdown(kill_workers=True)`` ends the workers
at once — all through its public interface, where the standard library's pool had to be read
through private attributes.

Why fresh processes: the ``"loky"`` start method execs a new interpreter for each worker (no
fork), so a worker inherits neither this process's loaded CasADi libraries, threads and locks
nor the evaluator caches of the problems planned here; each builds its own.

Why one executor per campaign, not loky's reusable executor: the reusable one is global to
the process and shared with anything else that asks for it (joblib's ``Parallel`` does), so
abandoning a campaign by killing its workers could kill someone else's tasks, and a campaign
could inherit workers started with other settings (or left broken by another user). A
campaign's own executor is started with it, ended with it (its workers gone when
:meth:`LocalProcesses.close` or :meth:`~LocalProcesses.abandon` returns) and, when a worker
dies, replaced by a new one of its own. Starting 2–8 interpreters costs about a second per
campaign, small against runs of seconds to hours.
"""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import loky
from loky.backend import get_context

from ..runner import execute

if TYPE_CHECKING:
    from ..cells import Cell


class LocalProcesses:
    """``jobs`` worker processes on this machine; robot evaluations use one thread each (the
    cores are shared by the processes)."""

    def __init__(self, jobs: int) -> None:
        if jobs < 1:
            raise ValueError(f"jobs={jobs} must be at least 1")
        self.capacity = jobs
        self.pool = self._new_pool()
        self._ended = False

    def _new_pool(self) -> loky.ProcessPoolExecutor:
        return loky.ProcessPoolExecutor(max_workers=self.capacity, context=get_context("loky"))

    def submit(self, cell: Cell) -> Any:
        try:
            return self.pool.submit(execute, cell.key, cell.config, 1)
        except cf.process.BrokenProcessPool:
            # a worker died since the last submission: one new pool replaces the broken one
            # for every cell it took down (their futures have failed; they are resubmitted)
            self.pool.shutdown(wait=True, kill_workers=True)
            self.pool = self._new_pool()
            return self.pool.submit(execute, cell.key, cell.config, 1)

    def wait_any(self, futures: Sequence[Any]) -> list[Any]:
        return list(cf.wait(futures, return_when=cf.FIRST_COMPLETED).done)

    def retry_after(self, exc: BaseException) -> bool:
        # loky's BrokenProcessPool (TerminatedWorkerError among them) derives from this one
        return isinstance(exc, cf.process.BrokenProcessPool)

    def abandon(self, futures: Sequence[Any]) -> None:
        # the workers never write to the store (the parent stores what they return), so
        # ending them mid-run loses nothing but the runs in flight
        for fut in futures:
            fut.cancel()
        self._end(kill=True)

    def close(self) -> None:
        self._end(kill=False)  # every run has returned: the workers stop when told

    def _end(self, kill: bool) -> None:
        if not self._ended:
            self._ended = True
            self.pool.shutdown(wait=True, kill_workers=kill)
