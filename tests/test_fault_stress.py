"""The stress test of worker deaths (slow): workers of ``bench run --jobs 2`` are killed at
random moments, between runs, mid-run and mid-result, with the machine loaded, until at least
:data:`KILLS` kills have landed; every campaign must complete, with every run stored, and give
the tables of an undisturbed run.

Run it with ``python -m pytest -m slow tests/test_fault_stress.py -s`` (``-s`` shows the tally).
"""

from __future__ import annotations

import collections
import contextlib
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest

from benchmark.experiments.backends.workers import IDLE_NAME
from benchmark.store import RunStore

from .test_faults import _workers_of, bench, fronts, stored

pytestmark = pytest.mark.slow

#: at least this many workers are killed over the campaigns ($TRAJBENCH_STRESS_KILLS for more)
KILLS = int(os.environ.get("TRAJBENCH_STRESS_KILLS", "50"))
#: a campaign that stores nothing for this long is hung (an undisturbed run stores a run about
#: every tenth of a second)
HUNG_AFTER_SECONDS = 90.0
#: many small cells with fronts of 100 points: results are nearly always in flight
ARGS = ["--problem", "zdt1,zdt2", "--algo", "nsga2,random", "--seeds", "20", "--budget", "600",
        "--pop", "100"]  # fmt: skip


@contextlib.contextmanager
def two_cpu_hogs() -> Iterator[None]:
    """Load: one busy process per core of this machine, for the duration of the block."""
    hogs = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"])
        for _ in range(os.cpu_count() or 2)
    ]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


def _running(pid: int) -> str:
    """The task a worker shows it runs (``cell <key>``, cut to 15 characters), or ``""``."""
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


def _campaign_under_fire(root: Path, rng: random.Random) -> tuple[int, bool]:
    """One ``bench run --jobs 2`` into ``root`` whose workers are killed at random moments,
    the next kill once three more runs are stored. A cell is killed at most twice (read from
    the worker's process name), so that none dies the three times that rightly make the
    campaign give up on it. Returns (kills, hung)."""
    proc = bench("run", *ARGS, "--name", "s", "--out", str(root), "--quiet", "--jobs", "2")
    kills, last_count, last_change = 0, 0, time.monotonic()
    armed_at, killed = 0, collections.Counter[str]()
    while proc.poll() is None:
        count = stored(root / "s") if (root / "s" / "runs").exists() else 0
        if count != last_count:
            last_count, last_change = count, time.monotonic()
        if time.monotonic() - last_change > HUNG_AFTER_SECONDS:
            for pid in [*_workers_of(proc.pid), proc.pid]:  # workers hold its output pipes
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            proc.communicate()
            return kills, True
        if count >= armed_at:
            time.sleep(rng.uniform(0.0, 0.25))  # between runs, mid-run or mid-result
            tasks = {w: _running(w) for w in _workers_of(proc.pid)}
            # a worker still starting ("python") may hold a retried cell: it is left alone
            eligible = [
                w
                for w, task in tasks.items()
                if task == IDLE_NAME or (task.startswith("cell ") and killed[task] < 2)
            ]
            if eligible and proc.poll() is None:
                victim = rng.choice(eligible)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(victim, signal.SIGKILL)
                    kills += 1
                    killed[tasks[victim]] += 1
                armed_at = stored(root / "s") + 3 if (root / "s" / "runs").exists() else 3
        time.sleep(0.01)
    _, err = proc.communicate()
    assert proc.returncode == 0, (err, [e["error"] for e in RunStore(root / "s").errors()])
    return kills, False


def test_random_worker_kills_under_load_never_hang_and_change_no_table(tmp_path: Path) -> None:
    calm = tmp_path / "calm"
    undisturbed = bench("run", *ARGS, "--name", "s", "--out", str(calm), "--quiet", "--jobs", "2")
    assert undisturbed.wait(timeout=600) == 0
    expected = fronts(calm / "s")
    rng = random.Random(20261224)
    total, campaigns, hangs = 0, 0, 0
    with two_cpu_hogs():
        while total < KILLS:
            root = tmp_path / f"fire-{campaigns}"
            kills, hung = _campaign_under_fire(root, rng)
            campaigns += 1
            total += kills
            if hung:
                hangs += 1
                continue
            assert not RunStore(root / "s").errors()
            got = fronts(root / "s")
            assert got.keys() == expected.keys()
            for key, front in expected.items():
                pd.testing.assert_frame_equal(got[key], front)
    print(f"\nstress: {total} worker kills over {campaigns} campaigns, {hangs} hung")
    assert hangs == 0, f"{hangs} of {campaigns} campaigns hung ({total} kills)"
