"""The in-process backend: each cell runs in this process, synchronously, as it is submitted."""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from ..runner import execute

if TYPE_CHECKING:
    from ...store import RunResult
    from ..cells import Cell


class InProcess:
    """One run at a time in this process; robot evaluations use every core (``threads=None``).

    A signal arriving during a run interrupts :meth:`submit` itself (the run is in this
    process), so there is never anything in flight to abandon.
    """

    capacity = 1

    def submit(self, cell: Cell) -> cf.Future[RunResult]:
        fut: cf.Future[RunResult] = cf.Future()
        fut.set_result(execute(cell.key, cell.config, None))
        return fut

    def wait_any(self, futures: Sequence[Any]) -> list[Any]:
        return list(cf.wait(futures, return_when=cf.FIRST_COMPLETED).done)

    def retry_after(self, exc: BaseException) -> bool:
        return False  # a run's own exceptions come back as results: nothing here dies

    def abandon(self, futures: Sequence[Any]) -> None:
        for fut in futures:
            fut.cancel()

    def close(self) -> None:
        return None
