"""Campaigns that survive faults: signals, closed pipes (more in the issue's fault table)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from benchmark.store import RunStore

ARGS = ["--problem", "zdt1", "--algo", "nsga2", "--seeds", "6", "--budget", "6000", "--pop", "20"]


def _default_sigint() -> None:
    # A shell without job control starts background jobs with SIGINT ignored, and Python then
    # keeps ignoring it: the child must not inherit how pytest itself was launched.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def bench(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "benchmark.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_sigint,
        **kwargs,
    )


def stored(root: Path) -> int:
    """Runs renamed into place (not the temporary ``.tmp-*`` folders being written)."""
    return sum(
        1 for p in (root / "runs").glob("*/record.json") if not p.parent.name.startswith(".")
    )


def fronts(root: Path) -> dict[str, pd.DataFrame]:
    store = RunStore(root)
    return {k: store.load(k).front for k in store.keys()}


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory: pytest.TempPathFactory) -> dict[str, pd.DataFrame]:
    out = tmp_path_factory.mktemp("calm")
    proc = bench("run", *ARGS, "--name", "f", "--out", str(out), "--quiet")
    assert proc.wait(timeout=300) == 0, proc.stderr.read() if proc.stderr else ""
    return fronts(out / "f")


def _workers_of(pid: int) -> list[int]:
    """The worker processes of the ``bench run`` process ``pid`` (its children but the
    multiprocessing resource tracker)."""
    children = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True, timeout=60)
    workers = []
    for child in map(int, children.stdout.split()):
        try:
            cmdline = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue  # ended meanwhile
        if b"resource_tracker" not in cmdline:
            workers.append(child)
    return workers


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie waiting to be reaped does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def _campaign_under_way(out: Path, *extra: str) -> tuple[subprocess.Popen, Path, list[int]]:
    """``bench run`` of :data:`ARGS` into ``out`` once its first run is stored: the process,
    its experiment folder and its worker processes."""
    root = out / "f"
    proc = bench("run", *ARGS, "--name", "f", "--out", str(out), "--quiet", *extra)
    deadline = time.monotonic() + 120
    while not stored(root) and time.monotonic() < deadline:
        time.sleep(0.05)  # wait for the first stored run: the campaign is under way
    if proc.poll() is not None:  # ended already: say how, with what it printed
        _, err = proc.communicate(timeout=60)
        pytest.fail(f"the campaign ended ({proc.returncode}) before it could be disturbed: {err}")
    return proc, root, _workers_of(proc.pid)


@pytest.mark.parametrize(("sig", "status", "jobs"), [
    (signal.SIGTERM, 143, "1"), (signal.SIGINT, 130, "1"), (signal.SIGTERM, 143, "2"),
])  # fmt: skip
def test_a_signal_stops_cleanly_and_the_same_command_completes(
    tmp_path: Path, undisturbed: dict[str, pd.DataFrame], sig: int, status: int, jobs: str
) -> None:
    proc, root, workers = _campaign_under_way(tmp_path, "--jobs", jobs)
    cmd = ["run", *ARGS, "--name", "f", "--out", str(tmp_path), "--quiet", "--jobs", jobs]
    assert len(workers) == (0 if jobs == "1" else int(jobs))
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    assert not [w for w in workers if _alive(w)]  # the workers ended with the campaign
    assert "interrupted by" in err and "remaining" in err and "Traceback" not in err
    store = RunStore(root)
    done = store.keys()
    assert 1 <= len(done) < 6
    assert all(store.check(k).status == "ok" for k in done)  # nothing half-written
    for key in [c.name for c in (root / "runs" / ".locks").iterdir()]:
        handle = store.try_lock(key.removesuffix(".lock"))
        assert handle is not None, f"{key} still locked"  # every lock released
        store.unlock(handle)
    again = bench(*cmd)
    assert again.wait(timeout=300) == 0
    assert not list((root / "runs").glob(".tmp-*"))
    completed = fronts(root)
    assert completed.keys() == undisturbed.keys()
    for k, front in undisturbed.items():
        pd.testing.assert_frame_equal(completed[k], front)


def test_output_into_a_closed_pipe_ends_quietly(tmp_path: Path) -> None:
    for args in (["list", "-v"], ["--help"]):
        read, write = os.pipe()
        proc = subprocess.Popen(
            [sys.executable, "-m", "benchmark.cli", *args], stdout=write, stderr=subprocess.PIPE
        )
        os.close(write)
        os.read(read, 10)
        os.close(read)  # like `| head -c 10`: the reader is gone
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert b"Traceback" not in err and b"BrokenPipeError" not in err


def test_a_full_disk_while_storing_records_the_run_as_failed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    import errno

    from benchmark import Experiment, run_experiment
    from benchmark.store import runs

    real = runs._fsync_file
    calls = {"n": 0}

    def failing(path: Path) -> None:
        calls["n"] += 1
        if calls["n"] == 5:  # the second run's second file: half of it is on disk
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path)

    monkeypatch.setattr(runs, "_fsync_file", failing)
    exp = Experiment(
        name="d", out=tmp_path, problems=["zdt1"], algorithms=["nsga2"], seeds=3, budget=200,
        pop=20,
    )  # fmt: skip
    summary = run_experiment(exp).campaign
    err = capsys.readouterr().err
    assert summary is not None and (summary.ran, summary.errors) == (3, 1)
    assert "error: storing run" in err and "No space left on device" in err
    store = RunStore(tmp_path / "d")
    assert len(store.keys()) == 2 and not list((tmp_path / "d" / "runs").glob(".tmp-*"))
    (failed,) = store.errors()
    assert "No space left on device" in failed["error"] and str(tmp_path) in failed["error"]
    monkeypatch.setattr(runs, "_fsync_file", real)
    again = run_experiment(exp).campaign
    assert again is not None and again.ran == 1 and len(store.keys()) == 3 and not store.errors()


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_ends_a_campaign_whose_workers_are_frozen_within_seconds(
    tmp_path: Path, sig: int, status: int
) -> None:
    proc, root, workers = _campaign_under_way(tmp_path, "--jobs", "2")
    assert len(workers) == 2
    for worker in workers:  # frozen mid-run or mid-result: alive, but never answering
        os.kill(worker, signal.SIGSTOP)
    time.sleep(0.5)
    sent = time.monotonic()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    took = time.monotonic() - sent
    assert proc.returncode == status, err
    assert took < 10, f"{took:.1f} s to end"
    assert not [w for w in workers if _alive(w)]  # killed, though stopped
    assert "interrupted by" in err and "Traceback" not in err
    store = RunStore(root)
    assert store.keys() and all(store.check(k).status == "ok" for k in store.keys())


def test_a_worker_killed_from_outside_leaves_the_tables_unchanged(
    tmp_path: Path, undisturbed: dict[str, pd.DataFrame]
) -> None:
    proc, root, workers = _campaign_under_way(tmp_path, "--jobs", "2")
    assert workers, "no worker processes found"
    os.kill(workers[-1], signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert not RunStore(root).errors()  # the cells it held were run again, not given up
    completed = fronts(root)
    assert completed.keys() == undisturbed.keys()
    for k, front in undisturbed.items():
        pd.testing.assert_frame_equal(completed[k], front)


DIES_ONCE = '''
import os
from pathlib import Path

from pymoo.algorithms.moo.nsga2 import NSGA2


class DiesOnce(NSGA2):
    def __init__(self, attempts, **kwargs):
        super().__init__(**kwargs)
        self.attempts = Path(attempts)

    def _initialize_infill(self):
        first = not self.attempts.exists()
        with self.attempts.open("a") as log:
            log.write(f"{os.getpid()}\\n")  # one line per attempt: the process that made it
        if first:
            os._exit(1)  # the process running the cell dies, this once
        return super()._initialize_infill()


def make(pop_size=20, attempts=""):
    """NSGA-II; with ``attempts`` (a file) one whose first attempt kills its process."""
    return DiesOnce(attempts, pop_size=pop_size) if attempts else NSGA2(pop_size=pop_size)
'''


def test_a_worker_that_dies_once_is_retried_in_a_fresh_process_and_succeeds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark import Experiment
    from benchmark.experiments import campaign

    monkeypatch.chdir(tmp_path)  # module:callable plug-ins come from the current folder
    (tmp_path / "dies_once.py").write_text(DIES_ONCE)
    attempts = tmp_path / "attempts.log"
    exp = Experiment(
        name="o", out=tmp_path / "out", problems=["zdt1"], seeds=1, budget=200, pop=20,
        algorithms=["dies_once:make", ("dies_once:make", {"attempts": str(attempts)})],
    )  # fmt: skip
    summary = campaign.run_campaign(exp, jobs=2)
    pids = attempts.read_text().split()
    assert len(pids) == 2 and pids[0] != pids[1]  # submitted again, to a new worker process
    assert (summary.ran, summary.errors) == (2, 0)  # and the second attempt succeeded
    store = RunStore(exp.directory)
    assert len(store.keys()) == 2 and not store.errors()
    by_kind = {
        "attempts" in run.record["config"]["algorithm"]["options"]: run.front
        for run in store.load_all()
    }
    pd.testing.assert_frame_equal(by_kind[False], by_kind[True])  # same seed, same NSGA-II


def test_four_processes_on_one_store_run_every_cell_once(tmp_path: Path) -> None:
    args = ["run", "--problem", "zdt1", "--algo", "nsga2,random", "--seeds", "20", "--budget",
            "200", "--pop", "20", "--quiet", "--name", "four", "--out", str(tmp_path)]  # fmt: skip
    procs = [bench(*args) for _ in range(4)]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    ran = [int(o.split(" run(s) done")[0].split()[-1]) for o in outs]
    assert sum(ran) == 40  # every cell once
    store = RunStore(tmp_path / "four")
    assert len(store.keys()) == 40 and all(store.check(k).status == "ok" for k in store.keys())
    serial = tmp_path / "serial"
    assert bench(*args[:-2], "--out", str(serial)).wait(timeout=300) == 0
    a, b = fronts(tmp_path / "four"), fronts(serial / "four")
    assert a.keys() == b.keys()
    for k in a:
        pd.testing.assert_frame_equal(a[k], b[k])


def test_a_dask_worker_killed_mid_campaign_is_survived(
    tmp_path: Path, undisturbed: dict[str, pd.DataFrame]
) -> None:
    import threading

    distributed = pytest.importorskip("distributed")
    from benchmark import Experiment
    from benchmark.experiments.campaign import run_campaign

    exp = Experiment(
        name="f", out=tmp_path, problems=["zdt1"], algorithms=["nsga2"], seeds=6, budget=6000,
        pop=20,
    )  # fmt: skip
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        outcome: dict[str, object] = {}
        worker = threading.Thread(
            target=lambda: outcome.update(summary=run_campaign(exp, scheduler=client))
        )
        worker.start()
        deadline = time.monotonic() + 120
        while not stored(tmp_path / "f"):
            assert time.monotonic() < deadline
            time.sleep(0.05)
        nanny = next(iter(cluster.workers.values()))
        os.kill(nanny.process.process.pid, signal.SIGKILL)  # the worker, not its nanny
        worker.join(timeout=300)
    summary = outcome["summary"]
    assert summary.ran == 6 and summary.errors == 0  # type: ignore[attr-defined]
    completed = fronts(tmp_path / "f")
    assert completed.keys() == undisturbed.keys()
    for k, front in undisturbed.items():
        pd.testing.assert_frame_equal(completed[k], front)


CRASHER = '''
import os

from pymoo.algorithms.moo.nsga2 import NSGA2


class Crashing(NSGA2):
    def _initialize_infill(self):
        os._exit(1)  # the process running the cell dies as the run starts


def make(pop_size=20, crash=0):
    """NSGA-II, or with crash=1 one whose process dies when it starts running."""
    return (Crashing if crash else NSGA2)(pop_size=pop_size)
'''


def crash_experiment(tmp_path: Path):
    from benchmark import Experiment

    (tmp_path / "crasher.py").write_text(CRASHER)
    return Experiment(
        name="c", out=tmp_path / "out", problems=["zdt1"],
        algorithms=["crasher:make", ("crasher:make", {"crash": 1})], seeds=2, budget=200, pop=20,
    )  # fmt: skip


def test_a_cell_whose_worker_always_dies_is_recorded_as_failed_and_the_rest_complete(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark.experiments import campaign

    monkeypatch.chdir(tmp_path)  # module:callable plug-ins come from the current folder
    exp = crash_experiment(tmp_path)
    summary = campaign.run_campaign(exp, jobs=2)
    # a broken pool fails every cell it held; each is then run again alone, so only the cells
    # whose own process dies use up their retries: every good cell completes in this run
    assert summary.ran == 4 and summary.errors == 2
    store = RunStore(exp.directory)
    assert len(store.keys()) == 2
    again = campaign.run_campaign(exp, jobs=2)  # the failed cells are retried, and fail again
    assert again.ran == 2 and again.errors == 2
    errors = store.errors()
    assert sorted(e["config"]["algorithm"]["options"].get("crash") for e in errors) == [1, 1]
    assert all(f"died {campaign.WORKER_RETRIES + 1} time(s)" in e["error"] for e in errors)


def test_dask_giving_up_on_a_cell_records_it_as_failed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    distributed = pytest.importorskip("distributed")
    import dask

    from benchmark.experiments import campaign

    monkeypatch.chdir(tmp_path)
    exp = crash_experiment(tmp_path)
    # LocalCluster closes a nanny whose worker is not back within lost-worker-timeout; a
    # worker killed over and over under load may not be, and the cluster would end up empty
    config = {
        "distributed.scheduler.allowed-failures": 1,
        "distributed.deploy.lost-worker-timeout": "1h",
    }
    with dask.config.set(config):
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            summary = campaign.run_campaign(exp, scheduler=client)
            # Dask counts a death against every task the dead worker held: a good cell given
            # up on that way is run again alone and completes in this same campaign
            store = RunStore(exp.directory)
            assert len(store.keys()) == 2
            assert (summary.ran, summary.errors) == (4, 2)
            again = campaign.run_campaign(exp, scheduler=client)  # the failed cells only
    errors = store.errors()
    assert all("KilledWorker" in e["error"] for e in errors)
    assert sorted(e["config"]["algorithm"]["options"].get("crash") for e in errors) == [1, 1]
    assert (again.ran, again.errors) == (2, 2) and len(store.keys()) == 2


def test_a_dask_cluster_without_workers_stops_the_campaign_with_a_clear_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    distributed = pytest.importorskip("distributed")
    from benchmark import Experiment
    from benchmark.experiments import campaign
    from benchmark.experiments.backends import dask as backend

    monkeypatch.setattr(backend, "NO_WORKERS_SECONDS", 1.0)
    monkeypatch.setattr(backend, "CHECK_SECONDS", 0.2)
    exp = Experiment(
        name="w", out=tmp_path, problems=["zdt1"], algorithms=["nsga2"], seeds=2, budget=200,
        pop=20,
    )  # fmt: skip
    with (
        distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        start = time.monotonic()
        with pytest.raises(backend.NoWorkers, match=r"no worker for \d+ s while 2 run\(s\)"):
            campaign.run_campaign(exp, scheduler=client)
        assert time.monotonic() - start < 60
    store = RunStore(exp.directory)
    assert not store.keys()
    for lock in (exp.directory / "runs" / ".locks").iterdir():  # every claim released
        handle = store.try_lock(lock.name.removesuffix(".lock"))
        assert handle is not None
        store.unlock(handle)


def test_a_file_in_the_way_of_a_run_folder_fails_that_run_with_its_path(
    tmp_path: Path, capsys
) -> None:
    from benchmark import Experiment, run_experiment
    from benchmark.experiments.cells import plan

    exp = Experiment(
        name="b", out=tmp_path, problems=["zdt1"], algorithms=["nsga2"], seeds=2, budget=200,
        pop=20,
    )  # fmt: skip
    blocked = plan(exp)[0].key
    runs = tmp_path / "b" / "runs"
    runs.mkdir(parents=True)
    (runs / blocked).write_text("a file where the run's folder belongs")
    summary = run_experiment(exp).campaign
    assert summary is not None and (summary.ran, summary.errors) == (2, 1)
    assert str(runs / blocked) in capsys.readouterr().err
    store = RunStore(tmp_path / "b")
    assert len(store.keys()) == 1 and not list(runs.glob(".tmp-*"))
    (error,) = store.errors()
    assert error["key"] == blocked and str(runs / blocked) in error["error"]
