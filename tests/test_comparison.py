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
    suite_comparison_markdown,
    suite_comparison_table,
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


# --------------------------------------------------------------------------------------------
# across a suite's instances

SUITE = "test-comparison"


@pytest.fixture(scope="module")
def suite_results(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    import problems
    from problems import SuiteMember

    members = [
        SuiteMember("zdt1", {"n_var": 6}, "zdt1/6", {"kind": "a"}),
        SuiteMember("zdt2", {"n_var": 6}, "zdt2/6", {"kind": "a"}),
        SuiteMember("zdt3", {"n_var": 6}, "zdt3/6", {"kind": "b"}),
        SuiteMember("dtlz2", {"n_obj": 2, "n_var": 6}, "dtlz2/2", {"kind": "b"}),
    ]
    # not built-in: the package's reference collections cover the built-in suites only
    problems.register_suite(SUITE, members, origin="tests.test_comparison", replace=True)
    exp = Experiment(
        name="suite-cmp",
        out=tmp_path_factory.mktemp("suite-comparison"),
        suites=[SUITE],
        algorithms=["nsga2", "random", "mopso"],
        seeds=3,
        budget=400,
        pop=20,
    )
    return run_experiment(exp)


def test_suite_comparison_ranks_the_per_instance_medians(suite_results) -> None:  # type: ignore[no-untyped-def]
    table = suite_comparison_table(suite_results, by="kind")
    assert list(dict.fromkeys(table.group)) == ["all", "kind = a", "kind = b"]
    assert table.groupby("group").instances.first().to_dict() == {
        "all": 4, "kind = a": 2, "kind = b": 2
    }  # fmt: skip
    summary = suite_results.summary()
    medians = summary[summary.indicator == "hv"].pivot(
        index="problem", columns="algorithm", values="median"
    )
    seconds = pace_seconds(suite_results)
    timed = equal_time_tidy(suite_results, seconds)
    time_medians = timed.pivot_table(
        index="problem", columns="algorithm", values="value", aggfunc="median"
    )
    done = timed.pivot_table(
        index="problem", columns="algorithm", values="evaluations", aggfunc="median"
    )
    for group, problems_in in (
        ("all", list(medians.index)),
        ("kind = a", ["zdt1[n_var=6]", "zdt2[n_var=6]"]),
        ("kind = b", ["dtlz2[n_obj=2,n_var=6]", "zdt3[n_var=6]"]),
    ):
        rows = table[table.group == group].set_index("algorithm")
        for side, m in (("", medians), ("time_", time_medians)):
            m = m.loc[problems_in]
            ranks = (-m).rank(axis=1, method="average").mean(axis=0)
            assert rows[f"{side}rank"].to_dict() == pytest.approx(ranks.to_dict())
            assert rows[f"{side}hv"].to_dict() == pytest.approx(m.median(axis=0).to_dict())
            assert rows[f"{side}wins"].sum() == pytest.approx(len(problems_in))
            assert rows[f"{side}tied"].loc[ranks.idxmin()]
        assert rows.time_evaluations.to_dict() == pytest.approx(
            done.loc[problems_in].median(axis=0).to_dict()
        )
    text = suite_comparison_markdown(table)
    assert text.startswith("**all** (4 instances; Friedman p = ")
    assert text.count("| mopso |") == 3
    with pytest.raises(ValueError, match=r"by='arm' is not a problem-group column; .*kind"):
        suite_comparison_table(suite_results, by="arm")
