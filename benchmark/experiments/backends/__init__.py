"""Where the runs of a campaign execute, behind one small protocol.

:class:`Backend` is what the campaign loop (:func:`~benchmark.experiments.campaign.execute_cells`)
needs of a place to run cells: submit one, wait for some to finish, say whether a failed
future is worth a second try, give up the runs in flight, close. Three implementations, one
module each, chosen by :func:`open_backend`:

- :class:`~.inprocess.InProcess` (``jobs=1``): each cell runs in this process as it is
  submitted; robot evaluations use every core;
- :class:`~.local.LocalProcesses` (``jobs>1``): fresh worker processes of a pool that belongs
  to the campaign, one pipe and one run each (:mod:`~.workers`); a worker that dies is
  replaced and its cell tried again;
- :class:`~.dask.DaskCluster` (``scheduler=``): the workers of a Dask cluster, checked for the
  planned plug-in versions and sent the single-file plug-ins before the first run.

Workers never write to the store: every backend returns each run's
:class:`~benchmark.store.RunResult` to the campaign, which stores it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

from .inprocess import InProcess

if TYPE_CHECKING:
    from ...store import RunResult
    from ..cells import Cell

__all__ = ["Backend", "RunFuture", "check_cells", "open_backend"]


class RunFuture(Protocol):
    """A submitted run: ``result()`` waits for its :class:`~benchmark.store.RunResult` and
    raises if the run could not finish (its worker died, the cluster gave up on it)."""

    def result(self) -> RunResult: ...


class Backend(Protocol):
    """Where runs execute. ``capacity`` is how many runs the campaign keeps in flight.

    Optional attributes the campaign reads: ``isolated`` (default False), whether a failure
    of :meth:`retry_after`'s kind belongs to its own cell only (one run per worker process);
    when not, the campaign re-runs such a cell alone before it blames it. ``own_retries``
    (default :data:`~benchmark.experiments.campaign.WORKER_RETRIES`), how often a cell whose
    own process died is run again.
    """

    capacity: int

    def submit(self, cell: Cell) -> RunFuture:
        """Start running ``cell``."""
        ...

    def wait_any(self, futures: Sequence[RunFuture]) -> list[RunFuture]:
        """Block until at least one of ``futures`` is finished; return the finished ones."""
        ...

    def retry_after(self, exc: BaseException) -> bool:
        """Whether a cell whose future raised ``exc`` is worth submitting again (the backend
        makes itself usable again on the next :meth:`submit`)."""
        ...

    def abandon(self, futures: Sequence[RunFuture]) -> None:
        """Give up the runs of ``futures`` at once (the campaign is being stopped)."""
        ...

    def close(self) -> None:
        """Release the backend's workers and connections."""
        ...


def check_cells(cells: Sequence[Cell], *, scheduler: Any = None) -> None:
    """Refuse, before anything is written, cells the chosen backend could not run: on Dask,
    a ``module:callable`` plug-in inside a package folder, which cannot be sent to the
    workers (:class:`~benchmark.plugins.PluginError`). Local backends run every cell."""
    if scheduler:
        from .dask import files_to_ship

        files_to_ship(list(cells))


def open_backend(cells: Sequence[Cell], *, jobs: int = 1, scheduler: Any = None) -> Backend:
    """The backend for ``jobs`` local processes or a Dask ``scheduler`` (an address or a
    ``distributed.Client``); on Dask, the workers are checked against ``cells`` first.
    Close it with :meth:`Backend.close`."""
    if scheduler:
        from .dask import DaskCluster  # Dask is imported only by the campaigns that use it

        return DaskCluster.connect(scheduler, cells)
    if jobs > 1:
        from .local import LocalProcesses

        return LocalProcesses(jobs)
    return InProcess()
