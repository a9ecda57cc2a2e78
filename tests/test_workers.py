"""The worker pool of ``bench run --jobs N`` (benchmark.experiments.backends.workers): a worker
that dies at any moment, even part-way through sending its result, fails its own task within
seconds and is replaced; a frozen one keeps only its own task waiting and never keeps the
pool from shutting down."""

from __future__ import annotations

import gc
import multiprocessing.connection as mpc
import os
import signal
import struct
import threading
import time

import pytest

from benchmark.experiments.backends.workers import WorkerDied, WorkerPool

#: a death must be noticed within this many seconds (it takes milliseconds)
NOTICED_WITHIN = 10.0


def square(x: int) -> int:
    return x * x


def raises() -> None:
    raise ValueError("the task's own error")


def dies() -> None:
    os._exit(3)


def _result_pipe() -> mpc.Connection:
    """In a worker: its end of the pipe to the pool."""
    (conn,) = [o for o in gc.get_objects() if isinstance(o, mpc.Connection) and not o.closed]
    return conn


def cut_off_then(freeze: bool) -> None:
    """Start a reply of 1 MB, send 100 bytes of it, then die (or freeze, alive, for good)."""
    os.write(_result_pipe().fileno(), struct.pack("!i", 1_000_000) + b"x" * 100)
    if freeze:
        os.kill(os.getpid(), signal.SIGSTOP)
    os._exit(1)


def finish(pool: WorkerPool, futures: list) -> float:
    """Wait for every one of ``futures``; the seconds it took."""
    start = time.monotonic()
    while not all(f.done() for f in futures):
        assert time.monotonic() - start < 120, "the pool hangs"
        pool.wait_any([f for f in futures if not f.done()], timeout=5.0)
    return time.monotonic() - start


@pytest.fixture
def pool():
    workers = WorkerPool(2)
    yield workers
    workers.shutdown(kill=True)


def test_results_and_a_tasks_own_exceptions_come_back(pool: WorkerPool) -> None:
    futures = [pool.submit(square, i) for i in range(6)] + [pool.submit(raises)]
    finish(pool, futures)
    assert [f.result() for f in futures[:6]] == [i * i for i in range(6)]
    with pytest.raises(ValueError, match="the task's own error"):
        futures[-1].result()
    assert pool.deaths == 0


@pytest.mark.parametrize("task", [dies, lambda: None], ids=["dies", "does-not-pickle"])
def test_a_death_or_a_bad_task_fails_only_its_own_future(pool: WorkerPool, task) -> None:
    slow = [pool.submit(time.sleep, 1.0)]
    bad = pool.submit(task, label="cell 42")
    took = finish(pool, [bad])
    assert took < NOTICED_WITHIN
    if task is dies:
        with pytest.raises(WorkerDied, match=r"died \(exit code 3\) running cell 42"):
            bad.result()
    else:
        assert bad.exception() is not None and not isinstance(bad.exception(), WorkerDied)
    finish(pool, slow)
    assert slow[0].exception() is None  # the other worker's task never noticed
    after = pool.submit(square, 7)
    finish(pool, [after])
    assert after.result() == 49  # a new worker took the dead one's place


def test_a_worker_dying_mid_result_is_noticed_not_waited_for(pool: WorkerPool) -> None:
    future = pool.submit(cut_off_then, False, label="cut off")
    took = finish(pool, [future])
    assert took < NOTICED_WITHIN
    with pytest.raises(WorkerDied, match="running cut off"):
        future.result()
    again = pool.submit(square, 3)
    finish(pool, [again])
    assert again.result() == 9 and pool.deaths == 1


def test_a_worker_frozen_mid_result_keeps_only_its_own_task_waiting(pool: WorkerPool) -> None:
    frozen = pool.submit(cut_off_then, True, label="frozen")
    time.sleep(1.0)  # its 100 bytes are in the pipe, the rest never comes
    start = time.monotonic()
    assert pool.wait_any([frozen], timeout=2.0) == []  # waited as asked, not for ever
    assert time.monotonic() - start < 2.0 + NOTICED_WITHIN
    others = [pool.submit(square, i) for i in range(4)]  # one worker left: they queue up
    finish(pool, others)
    assert [f.result() for f in others] == [0, 1, 4, 9] and not frozen.done()
    start = time.monotonic()
    pool.shutdown(kill=True)
    assert time.monotonic() - start < NOTICED_WITHIN
    assert isinstance(frozen.exception(), WorkerDied)


def test_a_long_reply_arriving_in_pieces_is_read_whole(pool: WorkerPool) -> None:
    future = pool.submit(bytes, 5_000_000)  # far more than a pipe holds: many reads
    finish(pool, [future])
    assert future.result() == bytes(5_000_000) and pool.deaths == 0


class Alarm(Exception):
    pass


def _ring(_signum: int, _frame: object) -> None:
    raise Alarm


@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(), reason="signals need the main thread"
)
def test_a_signal_reaches_a_pool_blocked_on_a_worker_frozen_mid_result() -> None:
    pool = WorkerPool(2)
    frozen = pool.submit(cut_off_then, True)
    other = pool.submit(time.sleep, 60)
    previous = signal.signal(signal.SIGALRM, _ring)
    signal.alarm(4)
    try:
        with pytest.raises(Alarm):  # like SIGTERM in a campaign: the handler raises
            pool.wait_any([frozen, other])  # no timeout: blocked until the signal
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    start = time.monotonic()
    pool.shutdown(kill=True)
    assert time.monotonic() - start < NOTICED_WITHIN
    assert isinstance(frozen.exception(), WorkerDied) and isinstance(other.exception(), WorkerDied)
