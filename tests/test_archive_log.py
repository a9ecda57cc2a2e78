"""The archive log: at every evaluation count it is the archive, one evaluation at a time.

The reference is the definition itself, written as plainly as possible: points offered one by
one to a list, a point entering when no listed point is no worse in every objective, and
pushing out the listed points it dominates.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from benchmark.experiments import archiving
from benchmark.experiments.archive_log import ArchiveLog, weakly_dominated_by
from benchmark.experiments.archiving import ArchivingProblem
from benchmark.store.archive import ALIVE, alive_at
from tests.test_archive_equivalence import Replay, random_batches


def sequential_archives(fs: list[np.ndarray], gs: list[np.ndarray]) -> list[list[int]]:
    """After each evaluation (1-based index e → entry e - 1), the evaluation indices in the
    archive in order of entry, by offering the points one at a time."""
    archive: list[tuple[int, np.ndarray]] = []
    out: list[list[int]] = []
    e = 0
    for f, g in zip(fs, gs, strict=True):
        for row in range(len(f)):
            e += 1
            p = f[row]
            if (g[row] <= 0).all() and not any((q <= p).all() for _, q in archive):
                archive = [(i, q) for i, q in archive if not ((p <= q).all() and (p < q).any())]
                archive.append((e, p))
            out.append([i for i, _ in archive])
    return out


def finite_batches(seed: int, n_obj: int, n_ieq: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    return random_batches(rng, n_obj, n_ieq, nan=False)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize(("n_obj", "n_ieq"), [(2, 0), (2, 2), (3, 1), (4, 3)])
@pytest.mark.parametrize("queue", [2048, 7])
def test_the_log_is_the_archive_after_every_single_evaluation(
    seed: int, n_obj: int, n_ieq: int, queue: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Grid-valued batches (ties, duplicates inside and across batches, rows infeasible, an
    all-infeasible batch, an infinite objective), merged a batch at a time or several at once."""
    monkeypatch.setattr(archiving, "_PENDING_ROWS", queue)
    batches = finite_batches(100 * seed + 10 * n_obj + n_ieq, n_obj, n_ieq)
    n_var = 2
    rng = np.random.default_rng(seed)
    wrapped = ArchivingProblem(Replay(batches, n_var), np.array([10**9]))
    for f, _ in batches:
        wrapped.evaluate(rng.random((len(f), n_var)))
    front = wrapped.F  # brings the archive, and the log, up to date
    log = wrapped.log
    assert log.broken is None
    want = sequential_archives([f for f, _ in batches], [g for _, g in batches])
    for e, members in enumerate(want, start=1):
        alive = alive_at(log.entered, log.dominated, e)
        assert log.entered[alive].tolist() == members, e
    # the end of the log is the run's front, row for row
    np.testing.assert_array_equal(log.F[log.alive], front)
    np.testing.assert_array_equal(log.X[log.alive], wrapped.X)
    np.testing.assert_array_equal(log.G[log.alive], wrapped.G)
    assert (log.dominated[log.alive] == ALIVE).all()
    assert np.all(np.diff(log.entered) > 0)
    ended = log.dominated != ALIVE
    assert (log.dominated[ended] > log.entered[ended]).all()


def test_a_nan_objective_abandons_the_log_and_says_where() -> None:
    log = ArchiveLog(1, 2, 0)
    log.add(
        np.zeros((2, 1)), np.array([[1.0, 2.0], [2.0, 1.0]]), np.zeros((2, 0)), np.array([1, 2])
    )
    assert len(log.F) == 2
    log.add(np.zeros((1, 1)), np.array([[np.nan, 0.0]]), np.zeros((1, 0)), np.array([7]))
    assert log.broken is not None and "evaluation 7" in log.broken
    assert len(log.F) == 0 and len(log.entered) == 0


@pytest.mark.parametrize("m", [2, 3])
def test_weak_dominance_by_a_set_matches_the_pairwise_definition(m: int) -> None:
    rng = np.random.default_rng(m)
    pts = rng.integers(0, 9, size=(400, m)).astype(float)
    from moocore import is_nondominated

    archive = np.unique(pts[:200], axis=0)
    archive = archive[is_nondominated(archive)]
    f = pts[200:]
    want = np.array([any((a <= p).all() for a in archive) for p in f])
    np.testing.assert_array_equal(weakly_dominated_by(f, archive), want)


# --- the log in the store ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def stored(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from benchmark import Experiment, run_experiment

    out = tmp_path_factory.mktemp("log")
    exp = Experiment(
        name="v",
        out=out,
        problems=["zdt1", ("paper", {"n_steps": 100})],
        algorithms=["nsga2", "mopso"],
        seeds=2,
        budget=500,
        pop=20,
    )
    run_experiment(exp)
    return out


def test_the_stored_log_gives_every_checkpoint_and_its_hypervolume(stored: Path) -> None:
    """The log is the source: the archive it gives at each checkpoint's evaluation count is the
    stored checkpoint, and so is its normalised hypervolume."""
    from benchmark import open_results
    from benchmark.indicators import normalised_hypervolume, normalize
    from benchmark.store import archive_at

    results = open_results(stored, "v")
    refs = results.reference_sets()
    assert len(results.runs) == 8
    for run in results.runs:
        assert run.record["format"] == 3 and run.record["details"]["archive_log"] == "exact"
        log, ck = run.archive_log, run.checkpoints
        assert log is not None and run.batches is not None
        assert int(run.batches["n_eval"].iloc[-1]) == run.record["counts"]["evaluations"]
        assert (np.diff(run.batches["elapsed_seconds"]) >= 0).all()
        assert (run.batches["eval_seconds"] <= run.batches["elapsed_seconds"] + 1e-9).all()
        ref = refs[run.config.problem.label]
        cols = [c for c in ck.columns if c.startswith("f")]
        for (_, n_eval), block in ck.groupby(["checkpoint", "n_eval"]):
            want = block[cols].dropna().to_numpy()
            got = archive_at(log, int(n_eval))[cols].to_numpy()
            np.testing.assert_array_equal(got, want)
            hv = [normalised_hypervolume(normalize(a, ref.ideal, ref.nadir)) for a in (got, want)]
            assert hv[0] == hv[1]
        np.testing.assert_array_equal(log[log.dominated == ALIVE][cols], run.front[cols])


def _rewrite(folder: Path, change: Callable[[dict[str, Any]], None]) -> None:
    from benchmark.store.integrity import seal, write_record

    record = json.loads((folder / "record.json").read_text())
    change(record)
    names = [n for n in record.pop("files") if (folder / n).is_file()]
    record.pop("record_sha256")
    write_record(folder, seal(record, folder, names))


def test_runs_of_the_old_format_still_report(stored: Path, tmp_path: Path) -> None:
    """A format-2 run (no log, no batch times) reads and reports from its checkpoints."""
    from benchmark import open_results

    copy = tmp_path / "old"
    shutil.copytree(stored, copy)
    folders = sorted((copy / "v" / "runs").glob("*/record.json"))
    for path in folders:
        for name in ("archive_log.parquet", "batches.parquet"):
            (path.parent / name).unlink()

        def downgrade(record: dict[str, Any]) -> None:
            record["format"] = 2
            record["details"].pop("archive_log")

        _rewrite(path.parent, downgrade)
    results = open_results(copy, "v")
    assert all(r.archive_log is None and r.batches is None for r in results.runs)
    pd.testing.assert_frame_equal(results.summary(), open_results(stored, "v").summary())


def test_a_log_that_disagrees_with_the_front_is_damage(stored: Path, tmp_path: Path) -> None:
    from benchmark.store import RunStore

    copy = tmp_path / "bad"
    shutil.copytree(stored, copy)
    store = RunStore(copy / "v")
    key = store.keys()[0]
    folder = store.runs / key
    log = pd.read_parquet(folder / "archive_log.parquet")
    log.loc[log.index[-1], "dominated"] = log["entered"].iloc[-1]  # out of order
    log.to_parquet(folder / "archive_log.parquet", index=False)
    _rewrite(folder, lambda record: None)  # consistently resealed: only the content is wrong
    assert "archive_log.parquet: evaluation indices out of order" in store.check(key).problems
    (folder / "archive_log.parquet").unlink()
    _rewrite(folder, lambda record: None)
    assert "archive_log.parquet: missing" in store.check(key).problems


def test_the_log_columns_read_alone_are_the_table_s(stored: Path, tmp_path: Path) -> None:
    """What the runtimes read (the log's index and objective columns, the batch times, without
    a DataFrame) is the stored table's, checked as the table is: a log out of order is damage."""
    from benchmark.store import RunStore
    from benchmark.store.integrity import DamagedRun

    store = RunStore(stored / "v")
    for key in store.keys():
        light, full = store.load(key), store.load(key)
        log, batches = full.archive_log, full.batches
        assert log is not None and batches is not None
        got = RunStore(stored / "v").stored(store.check(key, parse=False)).archive_arrays()
        assert got is not None
        fcols = [c for c in log.columns if c.startswith("f")]
        np.testing.assert_array_equal(got[0], log.entered)
        np.testing.assert_array_equal(got[1], log.dominated)
        np.testing.assert_array_equal(got[2], log[fcols].to_numpy())
        times = light.batch_times()
        assert times is not None
        np.testing.assert_array_equal(times[1], batches.elapsed_seconds)
    copy = tmp_path / "bad"
    shutil.copytree(stored, copy)
    bad = RunStore(copy / "v")
    key = bad.keys()[0]
    folder = bad.runs / key
    log = pd.read_parquet(folder / "archive_log.parquet")
    log.loc[log.index[-1], "dominated"] = log["entered"].iloc[-1]
    log.to_parquet(folder / "archive_log.parquet", index=False)
    _rewrite(folder, lambda record: None)
    run = bad.stored(bad.check(key, parse=False))
    with pytest.raises(DamagedRun, match="out of order"):
        run.archive_arrays()
