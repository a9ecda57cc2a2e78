"""The comparison at equal evaluations and at equal wall time (benchmark.studies.comparison):
the equal-time reading recomputed from each run's stored batch log and archive log."""

from __future__ import annotations

import numpy as np
import pytest

from benchmark import Experiment, run_experiment
from benchmark.store import archive_at
from benchmark.studies.comparison import (
    comparison_markdown,
    comparison_table,
    equal_time_tidy,
    pace_seconds,
    run_seconds,
)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    exp = Experiment(
        name="cmp",
        out=tmp_path_factory.mktemp("comparison"),
        problems=["zdt1"],
        algorithms=["nsga2", "random", "mopso"],
        seeds=3,
        budget=600,
        pop=20,
    )
    return run_experiment(exp)


def test_pace_is_the_median_whole_run_time_of_the_pace_setter(results) -> None:  # type: ignore[no-untyped-def]
    mine = [r.batch_times()[1][-1] for r in results.runs if r.config.algorithm.label == "nsga2"]
    assert pace_seconds(results) == {"zdt1": pytest.approx(float(np.median(mine)))}
    times = run_seconds(results)
    assert len(times) == 9 and (times.evaluations == 600).all()
    with pytest.raises(
        ValueError,
        match="pace_setter='nope' has no stored run; stored optimisers: mopso, nsga2, random",
    ):
        pace_seconds(results, "nope")


def test_equal_time_reads_each_run_at_the_batches_finished_by_then(results) -> None:  # type: ignore[no-untyped-def]
    t = pace_seconds(results)["zdt1"]
    tidy = equal_time_tidy(results, {"zdt1": t}).set_index(["algorithm", "seed"])
    final = results.tidy()
    final = final[final.indicator == "hv"].set_index(["algorithm", "seed"])["value"]
    cut = 0
    for run in results.runs:
        ident = (run.config.algorithm.label, run.config.seed_index)
        n_eval, elapsed = run.batch_times()
        k = int(np.searchsorted(elapsed, t, side="right"))
        done = int(n_eval[k - 1]) if k else 0
        assert tidy.loc[ident, "evaluations"] == done
        if done == 600:  # finished within the time: the final front's hypervolume
            assert tidy.loc[ident, "value"] == pytest.approx(final.loc[ident], abs=1e-12)
        else:  # cut: the archive after `done` evaluations, from the archive log
            cut += 1
            archive = archive_at(run.archive_log, done)
            assert len(archive) <= len(run.front) + 600
            assert tidy.loc[ident, "value"] <= final.loc[ident] + 1e-12
    # the pace-setter's median time cuts at least its slowest run
    assert cut >= 1


def test_comparison_table_and_markdown(results) -> None:  # type: ignore[no-untyped-def]
    table = comparison_table(results)
    assert table.algorithm.iloc[0] == table.best.iloc[0]
    assert set(table.algorithm) == {"nsga2", "random", "mopso"}
    assert (table.seconds == pace_seconds(results)["zdt1"]).all()
    assert table.time_evaluations.between(0, 600).all()
    text = comparison_markdown(table)
    assert text.startswith("**zdt1** (equal time: ")
    assert (
        text.count("| best |") >= 1 and len(text.splitlines()) == 2 + 2 + 3
    )  # title, blank, header, rule, rows
