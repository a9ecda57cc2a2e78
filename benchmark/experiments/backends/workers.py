"""A pool of worker processes with one private pipe each: a worker that dies at any moment is
noticed at once, its one task fails, and nothing else waits on it.

Why not loky's or the standard library's executor: both carry every worker's results over
one shared pipe, read by a manager thread. A worker killed while writing a result leaves a
partial message on that pipe; the manager thread then blocks reading the rest of it, forever
(the pipe has other writers, so no end-of-file ever comes), and shutting the executor down
joins that thread, so even SIGTERM hangs. Here each worker has its own duplex pipe and is
the only process holding the far end: when it dies, mid-task or mid-result, the pipe reports
end-of-file and the process's sentinel becomes ready, both within milliseconds. The parent
reads in its main thread (no helper thread to join), so a signal always reaches it, and it
reads only what has arrived: a reply is gathered piece by piece as the pipe has data and
unpickled once complete, so a worker frozen part-way through its reply (stopped, or starved
of memory) keeps only its own task waiting, never the parent.

Why fresh interpreters (the ``spawn`` start method): a worker inherits neither the parent's
loaded CasADi libraries, threads and locks nor another worker's pipe ends (only the
descriptors passed to it survive the exec).

One task per worker at a time, so the cell whose worker died is known exactly.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import contextlib
import multiprocessing as mp
import multiprocessing.connection as mpc
import os
import pickle
import signal
import struct
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

#: seconds between checks of a worker on its parent (a worker whose parent is gone exits)
PARENT_CHECK_SECONDS = 1.0

#: what an idle worker is called in ``ps`` (a busy one shows the first 15 characters of its
#: task's label, e.g. ``cell 3f2a9c01d4``)
IDLE_NAME = "trajbench-idle"

#: seconds a worker asked to stop gets before it is killed
STOP_GRACE_SECONDS = 2.0


class WorkerDied(RuntimeError):
    """The process running a task ended before it returned the task's result (a crash, the
    OOM killer, a ``kill -9``, a result cut off part-way)."""


class PoolClosed(RuntimeError):
    """A task was submitted to a pool that has been shut down."""


def _serve(conn: mpc.Connection, parent: int) -> None:
    """A worker's life: run each ``(function, args)`` received on ``conn`` and send back
    ``(True, result)`` or ``(False, exception)``; end on ``None``, on end-of-file, or when
    the parent process ``parent`` is gone."""
    # Ctrl-C reaches the whole process group: the parent decides, and ends its workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _name_process(IDLE_NAME)
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        label, task = message
        _name_process(label or "task")  # before unpickling the task, which may import a lot
        try:
            function, args = pickle.loads(task)
            reply: tuple[bool, Any] = (True, function(*args))
        except BaseException as exc:
            reply = (False, exc)
        _name_process(IDLE_NAME)
        try:
            conn.send(reply)
        except (BrokenPipeError, EOFError):
            return  # the parent is gone
        except Exception as exc:  # the result (or the exception) does not pickle
            conn.send((False, RuntimeError(f"the task's reply could not be sent: {exc!r}")))


def _name_process(name: str) -> None:
    """Show what this worker runs in ``ps`` and ``top`` (Linux: the first 15 characters)."""
    with contextlib.suppress(OSError):
        with open("/proc/self/comm", "w") as comm:
            comm.write(name[:15])


def _exit_with_parent(parent: int) -> None:
    # a worker busy with a run reads nothing, so it would not see its pipe close
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_SECONDS)
    os._exit(1)


#: bytes read from a worker's pipe at a time
READ_CHUNK = 1 << 20


@dataclass
class _Worker:
    process: Any  # multiprocessing's SpawnProcess
    conn: mpc.Connection
    future: cf.Future[Any] | None = None
    task: str = ""
    #: the part of the worker's reply read so far (the framing of ``Connection.send``)
    reply: bytearray = field(default_factory=bytearray)


def _complete(buffer: bytearray) -> bytes | None:
    """The message in ``buffer`` once all of it has arrived, else None.

    ``Connection.send`` frames a message as a 4-byte big-endian signed length, or, for
    messages of 2 GiB and more, -1 followed by an 8-byte unsigned length, then the bytes.
    """
    if len(buffer) < 4:
        return None
    (size,) = struct.unpack("!i", buffer[:4])
    start = 4
    if size == -1:
        if len(buffer) < 12:
            return None
        (size,) = struct.unpack("!Q", buffer[4:12])
        start = 12
    if len(buffer) < start + size:
        return None
    return bytes(buffer[start : start + size])


@dataclass
class _Queued:
    future: cf.Future[Any]
    function: Callable[..., Any]
    args: tuple[Any, ...]
    label: str = ""


class WorkerPool:
    """``size`` worker processes, started on demand and replaced when one dies.

    :meth:`submit` returns a :class:`concurrent.futures.Future`; results are read only while
    :meth:`wait_any` runs (in the caller's thread). A future whose worker died fails with
    :class:`WorkerDied`; the pool stays usable and starts a new worker for the next task.
    """

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"size={size} must be at least 1")
        self.size = size
        self._context = mp.get_context("spawn")
        self._workers: list[_Worker] = []
        self._queue: collections.deque[_Queued] = collections.deque()
        self._closed = False
        #: how many workers died under a task, and were replaced
        self.deaths = 0

    # --- the caller's side -------------------------------------------------------------------

    def submit(self, function: Callable[..., Any], *args: Any, label: str = "") -> cf.Future[Any]:
        """Run ``function(*args)`` in a worker (both must pickle); ``label`` names the task in
        a :class:`WorkerDied` message."""
        if self._closed:
            raise PoolClosed("the worker pool is shut down")
        future: cf.Future[Any] = cf.Future()
        self._queue.append(_Queued(future, function, args, label))
        self._dispatch()
        return future

    def wait_any(self, futures: Sequence[cf.Future[Any]], timeout: float | None = None) -> list:
        """Block until one of ``futures`` is done (or ``timeout`` seconds pass); the done ones."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            done = [f for f in futures if f.done()]
            if done or not futures:
                return done
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                return []
            self._poll(1.0 if left is None else min(left, 1.0))

    def shutdown(self, kill: bool = False) -> None:
        """End every worker: at once (``kill``), or after its current task. Queued tasks and,
        with ``kill``, running ones are cancelled. Returns once every worker has ended."""
        self._closed = True
        for queued in self._queue:
            queued.future.cancel()
        self._queue.clear()
        if not kill:
            while any(w.future is not None for w in self._workers):
                self._poll(1.0)
        for worker in self._workers:
            if kill:
                _kill(worker.process)
            else:
                with contextlib.suppress(OSError):
                    worker.conn.send(None)
        end = time.monotonic() + STOP_GRACE_SECONDS
        for worker in self._workers:
            worker.process.join(max(0.0, end - time.monotonic()))
            if worker.process.is_alive():
                _kill(worker.process)
                worker.process.join(STOP_GRACE_SECONDS)
            worker.conn.close()
            _fail(worker, "the pool was shut down")
        self._workers.clear()

    # --- the pool's side ---------------------------------------------------------------------

    def _start_worker(self) -> _Worker:
        parent_end, child_end = self._context.Pipe(duplex=True)
        process = self._context.Process(
            target=_serve, args=(child_end, os.getpid()), daemon=True, name="trajbench-worker"
        )
        process.start()
        child_end.close()  # the worker must hold the only far end: its death is then an EOF
        worker = _Worker(process, parent_end)
        self._workers.append(worker)
        return worker

    def _dispatch(self) -> None:
        """Hand queued tasks to idle workers, starting workers up to ``size``."""
        while self._queue:
            idle = next((w for w in self._workers if w.future is None), None)
            if idle is None:
                if len(self._workers) >= self.size:
                    return
                idle = self._start_worker()
            queued = self._queue.popleft()
            if not queued.future.set_running_or_notify_cancel():
                continue
            idle.future, idle.task = queued.future, queued.label
            try:
                idle.conn.send((queued.label, pickle.dumps((queued.function, queued.args))))
            except (BrokenPipeError, ConnectionResetError, EOFError):
                self._bury(idle)  # it died while idle: the task fails like any other
            except Exception as exc:  # the task does not pickle: its fault, not the worker's
                idle.future, idle.task = None, ""
                queued.future.set_exception(exc)

    def _poll(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for a reply or a death among the busy workers; handle it."""
        busy = [w for w in self._workers if w.future is not None]
        if not busy:
            time.sleep(min(timeout, 0.05))
            return
        ready = set(mpc.wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout))
        for worker in busy:
            died = worker.process.sentinel in ready
            ended = False  # the pipe reached end-of-file: the worker closed it, or died
            if worker.conn in ready:
                ended = self._read(worker)
            # a reply sent just before a normal exit is read, not mistaken for a death
            while died and not ended and mpc.wait([worker.conn], 0):
                ended = self._read(worker)
            message = _complete(worker.reply)
            if message is not None:
                worker.reply.clear()
                self._deliver(worker, message)
            elif died or ended:
                self._bury(worker)  # mid-task, or mid-reply: the message is cut off
        self._dispatch()

    def _read(self, worker: _Worker) -> bool:
        """Read what has arrived on ``worker``'s pipe (it is ready, so this does not block);
        whether the pipe is at its end."""
        try:
            data = os.read(worker.conn.fileno(), READ_CHUNK)
        except OSError:
            return True
        worker.reply += data
        return not data

    def _deliver(self, worker: _Worker, message: bytes) -> None:
        """Resolve ``worker``'s future with the reply ``message``; the worker is idle again."""
        future, worker.future, worker.task = worker.future, None, ""
        assert future is not None
        try:
            ok, value = pickle.loads(message)
        except Exception as exc:  # e.g. an exception class that cannot be rebuilt here
            ok, value = False, RuntimeError(f"the task's reply could not be read: {exc!r}")
        if ok:
            future.set_result(value)
        else:
            future.set_exception(value)

    def _bury(self, worker: _Worker) -> None:
        """``worker`` died: fail its task, forget it (a new worker takes its place)."""
        worker.process.join(STOP_GRACE_SECONDS)
        if worker.process.is_alive():  # its pipe broke but it lives on: make sure
            _kill(worker.process)
            worker.process.join(STOP_GRACE_SECONDS)
        worker.conn.close()
        self._workers.remove(worker)
        self.deaths += 1
        code = worker.process.exitcode
        how = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
        _fail(worker, f"worker process {worker.process.pid} died ({how})")


def _fail(worker: _Worker, why: str) -> None:
    if worker.future is not None and not worker.future.done():
        task = f" running {worker.task}" if worker.task else ""
        worker.future.set_exception(WorkerDied(f"{why}{task}"))
    worker.future = None


def _kill(process: Any) -> None:
    with contextlib.suppress(OSError, AttributeError):
        process.kill()
