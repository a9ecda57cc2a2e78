"""The Dask backend (``bench run --scheduler ADDRESS``) and what reaches its workers.

Before the first run every worker must have the planned version of each plug-in distribution
(:func:`check_worker_versions`) and receives the single-file ``module:callable`` plug-ins
(:func:`files_to_ship`).

Dask retries a task whose worker died by itself (``distributed.scheduler.allowed-failures``)
and raises ``KilledWorker`` when it gives up. It counts a death against *every* task the dead
worker held, so a good cell that shared a worker with a crashing one can be given up on too:
the campaign therefore runs a cell that met ``KilledWorker`` again alone (nothing else of the
campaign in flight), where every death is its own, and records it as failed only if Dask
gives up on it there as well.

A cluster can lose every worker for good (a node gone; or a ``LocalCluster`` whose nanny is
closed because its worker, dying over and over, was not back within
``distributed.deploy.lost-worker-timeout``). Dask then keeps the tasks queued for ever, so the
campaign checks: after :data:`NO_WORKERS_SECONDS` with no worker and runs waiting it stops
with :class:`NoWorkers` (the stored runs stay; the same command completes the rest).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ... import plugins
from ..runner import execute

if TYPE_CHECKING:
    from ..cells import Cell


#: seconds without a single worker, runs waiting, before the campaign gives up on the cluster
NO_WORKERS_SECONDS = 300.0

#: seconds between checks of the cluster's workers while the campaign waits for results
CHECK_SECONDS = 5.0


class NoWorkers(RuntimeError):
    """The Dask cluster has had no worker for :data:`NO_WORKERS_SECONDS` while runs waited."""


class DaskCluster:
    """The workers of a Dask cluster; two runs in flight per worker so none idles between
    runs; robot evaluations use one thread each."""

    def __init__(self, client: Any, cells: Sequence[Cell], *, owns_client: bool = False) -> None:
        self.client = client
        self.owns_client = owns_client
        workers = len(client.scheduler_info().get("workers", {})) or 1
        self.capacity = 2 * workers
        check_worker_versions(client, cells)
        for path in files_to_ship(cells):
            client.upload_file(str(path))

    @classmethod
    def connect(cls, scheduler: Any, cells: Sequence[Cell]) -> DaskCluster:
        """The backend on ``scheduler`` (an address, or a ``distributed.Client`` that stays
        open after :meth:`close`)."""
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - dependency declared
            raise RuntimeError(
                "--scheduler needs Dask distributed: pip install distributed"
            ) from None
        if isinstance(scheduler, Client):
            return cls(scheduler, cells)
        client = Client(scheduler)
        try:
            return cls(client, cells, owns_client=True)
        except BaseException:
            client.close()
            raise

    def submit(self, cell: Cell) -> Any:
        return self.client.submit(execute, cell.key, cell.config, 1, pure=False)

    def wait_any(self, futures: Sequence[Any]) -> list[Any]:
        from distributed import wait

        alone_since: float | None = None  # when the cluster was first seen without workers
        while True:
            try:
                return list(
                    wait(futures, timeout=CHECK_SECONDS, return_when="FIRST_COMPLETED").done
                )
            except TimeoutError:
                pass
            if self.client.nthreads():
                alone_since = None
                continue
            now = time.monotonic()
            alone_since = now if alone_since is None else alone_since
            if now - alone_since >= NO_WORKERS_SECONDS:
                raise NoWorkers(
                    f"the Dask cluster {self.client.scheduler.address} has had no worker for "
                    f"{now - alone_since:.0f} s while {len(futures)} run(s) waited; start "
                    "workers (dask worker ADDRESS) and run the same command again: the stored "
                    "runs are kept"
                )

    #: a dying worker takes every task it held down with it: suspects are re-run alone
    isolated = False
    #: once alone, ``KilledWorker`` is final: the scheduler has already retried the cell
    own_retries = 0

    def retry_after(self, exc: BaseException) -> bool:
        return type(exc).__name__ == "KilledWorker"

    def abandon(self, futures: Sequence[Any]) -> None:
        for fut in futures:
            fut.cancel()

    def close(self) -> None:
        if self.owns_client:
            self.client.close()


def check_worker_versions(client: Any, cells: Sequence[Cell]) -> None:
    """Refuse a campaign whose plug-in distributions are missing, or at another version, on
    some Dask worker (its runs would fail or, worse, run other code than was planned)."""
    wanted = sorted(
        {
            (str(plugin["distribution"]), plugin.get("version"))
            for cell in cells
            for plugin in (cell.config.problem.plugin, cell.config.algorithm.plugin)
            if plugin and plugin.get("distribution")
        }
    )
    for dist, version in wanted:
        found = client.run(installed_version, dist)
        wrong = {w: v for w, v in found.items() if v != version}
        if wrong:
            seen = ", ".join(f"{w}: {v or 'not installed'}" for w, v in sorted(wrong.items()))
            raise plugins.PluginError(
                f"plug-in distribution {dist} {version} is not what every Dask worker has ({seen}); "
                "install that version on the workers or run without --scheduler"
            )


def installed_version(distribution: str) -> str | None:
    """The version of ``distribution`` installed in this process's environment, or None."""
    from importlib import metadata

    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def files_to_ship(cells: Sequence[Cell]) -> list[Path]:
    """The source files of the ``module:callable`` plug-ins that belong to no distribution
    (Dask workers must receive them); a module inside a package folder, which a file upload
    cannot carry, raises :class:`~benchmark.plugins.PluginError`."""
    files: list[Path] = []
    for cell in cells:
        for kind, part in (
            ("problems", cell.config.problem),
            ("algorithms", cell.config.algorithm),
        ):
            plugin = part.plugin
            if plugin is None or plugin.get("distribution") or "entry_point" in plugin:
                continue
            module = part.name.partition(":")[0]
            path = plugins.module_file(kind, part.name)
            if path is None or "." in module or path.name == "__init__.py":
                raise plugins.PluginError(
                    f"{kind[:-1]} {part.name!r} is a module of a package folder, which cannot "
                    "be sent to Dask workers; install it as a package (pip install -e DIR) on "
                    "every worker, or run without --scheduler"
                )
            if path not in files:
                files.append(path)
    return files
