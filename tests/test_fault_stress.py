"""The stress test of worker deaths (slow): workers of ``bench run --jobs 2`` are killed at
random moments, between runs, mid-run and mid-result, with the machine loaded, until at least
:data:`KILLS` kills have landed; every campaign must complete, with every run stored, and give
the tables of an undisturbed run.

Run it with ``python -m pytest -m slow tests/test_fault_stress.py -s`` (``-s`` shows the tally).
"""

from __future__ import annotations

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


def _campaign_under_fire(root: Path, rng: random.Random) -> tuple[int, bool, int]:
    """One ``bench run --jobs 2`` into ``root`` whose workers are killed at random moments;
    after each kill, the next waits until three more runs are stored, so that a cell rarely
    dies three times (and is then rightly given up on: the same command completes it).
    Returns (kills, hung, cells given up on)."""
    proc = bench("run", *ARGS, "--name", "s", "--out", str(root), "--quiet", "--jobs", "2")
    kills, last_count, last_change = 0, 0, time.monotonic()
    armed_at = 0
    while proc.poll() is None:
        count = stored(root / "s") if (root / "s" / "runs").exists() else 0
        if count != last_count:
            last_count, last_change = count, time.monotonic()
        if time.monotonic() - last_change > HUNG_AFTER_SECONDS:
            for pid in [*_workers_of(proc.pid), proc.pid]:  # workers hold its output pipes
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
            proc.communicate()
            return kills, True, 0
        if count >= armed_at:
            time.sleep(rng.uniform(0.0, 0.25))  # between runs, mid-run or mid-result
            workers = _workers_of(proc.pid)
            if workers and proc.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(rng.choice(workers), signal.SIGKILL)
                    kills += 1
                armed_at = stored(root / "s") + 3 if (root / "s" / "runs").exists() else 3
        time.sleep(0.01)
    _, err = proc.communicate()
    errors = [e["error"] for e in RunStore(root / "s").errors()]
    assert proc.returncode == (1 if errors else 0), err
    # a cell is given up on only for dying three times, each time by our SIGKILL
    assert all("died 3 time(s)" in e and "killed by signal 9" in e for e in errors), errors
    if errors:  # the same command, undisturbed, completes the experiment
        again = bench("run", *ARGS, "--name", "s", "--out", str(root), "--quiet", "--jobs", "2")
        assert again.wait(timeout=600) == 0
    return kills, False, len(errors)


def test_random_worker_kills_under_load_never_hang_and_change_no_table(tmp_path: Path) -> None:
    calm = tmp_path / "calm"
    undisturbed = bench("run", *ARGS, "--name", "s", "--out", str(calm), "--quiet", "--jobs", "2")
    assert undisturbed.wait(timeout=600) == 0
    expected = fronts(calm / "s")
    rng = random.Random(20261224)
    total, campaigns, hangs, given_up = 0, 0, 0, 0
    with two_cpu_hogs():
        while total < KILLS:
            root = tmp_path / f"fire-{campaigns}"
            kills, hung, lost = _campaign_under_fire(root, rng)
            campaigns += 1
            total += kills
            given_up += lost
            if hung:
                hangs += 1
                continue
            assert not RunStore(root / "s").errors()
            got = fronts(root / "s")
            assert got.keys() == expected.keys()
            for key, front in expected.items():
                pd.testing.assert_frame_equal(got[key], front)
    print(
        f"\nstress: {total} worker kills over {campaigns} campaigns, {hangs} hung, "
        f"{given_up} cell(s) given up on after three deaths and completed by a second run"
    )
    assert hangs == 0, f"{hangs} of {campaigns} campaigns hung ({total} kills)"
