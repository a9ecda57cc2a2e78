"""The comparison at equal evaluations and at equal wall time (benchmark.analysis.comparison):
each side is the summary of its own experiment, the equal-time one run with a time budget
(no optimiser sets the pace)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from benchmark import Experiment, run_experiment
from benchmark.analysis.comparison import (
    comparison_table,
    run_seconds,
    suite_comparison_table,
    timed_runs,
)
from benchmark.results import Results
from studies.comparison import (
    comparison_cells,
    comparison_markdown,
    printed_verdict,
    suite_comparison_markdown,
    verdict_changes,
)

#: seconds of each equal-time run's own clock: long enough for several generations
TIME_BUDGET = 0.3


def _pair(tmp: Path, name: str, **kw: Any) -> tuple[Results, Results]:
    """The same cells run twice: at an evaluation budget, and at a time budget uncapped."""
    common = dict(algorithms=["nsga2", "random", "mopso"], seeds=3, pop=20, **kw)
    equal = run_experiment(Experiment(name=name, out=tmp, budget=400, **common))
    timed = run_experiment(
        Experiment(name=f"{name}-time", out=tmp, time_budget=TIME_BUDGET, **common)
    )
    return equal, timed


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> tuple[Results, Results]:
    return _pair(tmp_path_factory.mktemp("comparison"), "cmp", problems=["zdt1"])


def test_run_seconds_and_the_timed_runs(pair: tuple[Results, Results]) -> None:
    equal, timed = pair
    times = run_seconds(equal)
    assert len(times) == 9 and (times.evaluations == 400).all()
    clock = timed_runs(timed)
    assert len(clock) == 9 and (clock.time_budget == TIME_BUDGET).all()
    assert (clock.stopped_by == "time").all() and (clock.clock_seconds >= TIME_BUDGET).all()
    with pytest.raises(ValueError, match=r"9 run\(s\) of the equal-time experiment have no time"):
        timed_runs(equal)


def test_the_equal_time_side_is_the_timed_experiments_summary(
    pair: tuple[Results, Results],
) -> None:
    equal, timed = pair
    table = comparison_table(equal, timed).set_index("algorithm")
    assert set(table.index) == {"nsga2", "random", "mopso"}
    for side, results in (("", equal), ("time_", timed)):
        s = results.summary()
        s = s[s.indicator == "hv"].set_index("algorithm")
        hv = "hv" if not side else "time_hv"
        assert table[hv].to_dict() == pytest.approx(s["median"].to_dict())
        assert table[f"{side}p_holm"].fillna(-1).to_dict() == s.p_holm.fillna(-1).to_dict()
    rec = timed.records().groupby("algorithm")["counts.evaluations"].median()
    assert table.time_evaluations.to_dict() == pytest.approx(rec.to_dict())
    assert (table.seconds == TIME_BUDGET).all()
    whole = run_seconds(equal).groupby("algorithm").seconds.median()
    assert table.run_seconds.to_dict() == pytest.approx(whole.to_dict())


def test_comparison_cells_and_markdown(pair: tuple[Results, Results]) -> None:
    table = comparison_table(*pair)
    ((name, title, rows),) = comparison_cells(table)
    assert name == "zdt1"
    assert title == f"**zdt1** (time budget: {TIME_BUDGET:.2f} s)"
    assert len(rows) == 4 and rows[0][0] == "algorithm" and rows[1][0] == table.best.iloc[0]
    assert rows[1][2] == "best"
    text = comparison_markdown(table)
    assert text.startswith(title) and len(text.splitlines()) == 2 + 2 + 3  # title, blank, table


# --------------------------------------------------------------------------------------------
# across a suite's instances

SUITE = "test-comparison"


@pytest.fixture(scope="module")
def suite_pair(tmp_path_factory: pytest.TempPathFactory) -> tuple[Results, Results]:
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
    return _pair(tmp_path_factory.mktemp("suite-comparison"), "suite-cmp", suites=[SUITE])


def test_suite_comparison_ranks_the_per_instance_medians(
    suite_pair: tuple[Results, Results],
) -> None:
    suite_results, timed = suite_pair
    table = suite_comparison_table(suite_results, timed, by="kind")
    assert list(dict.fromkeys(table.group)) == ["all", "kind = a", "kind = b"]
    assert table.groupby("group").instances.first().to_dict() == {
        "all": 4, "kind = a": 2, "kind = b": 2
    }  # fmt: skip
    summary = suite_results.summary()
    medians = summary[summary.indicator == "hv"].pivot(
        index="problem", columns="algorithm", values="median"
    )
    summary = timed.summary()
    time_medians = summary[summary.indicator == "hv"].pivot(
        index="problem", columns="algorithm", values="median"
    )
    done = timed_runs(timed).pivot_table(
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
            assert rows[f"{side}not_separated"].loc[ranks.idxmin()]
        assert rows.time_evaluations.to_dict() == pytest.approx(
            done.loc[problems_in].median(axis=0).to_dict()
        )
    text = suite_comparison_markdown(table)
    assert text.startswith("**all** (4 instances; Friedman p = ")
    assert text.count("| mopso |") == 3
    with pytest.raises(ValueError, match=r"by='arm' is not a problem-group column; .*kind"):
        suite_comparison_table(suite_results, timed, by="arm")


def test_the_printed_verdict_is_the_tables_and_a_change_is_named(
    pair: tuple[Results, Results],
) -> None:
    table = comparison_table(*pair)
    ((_, _, rows),) = comparison_cells(table)
    for side, prefix in (("equal evaluations", ""), ("equal time", "time_")):
        best, top = printed_verdict(rows, side)
        assert best == table[f"{prefix}best"].iloc[0]
        kept = table[(table.algorithm == best) | (table[f"{prefix}p_holm"] >= 0.05)]
        assert top == ", ".join(sorted(kept.algorithm))
    other = [rows[0]] + [
        [r[0], r[1], "0.001" if r[2] == "best" else r[2], *r[3:]] for r in rows[1:]
    ]
    runner_up = other[2][0]
    other[2][2] = "best"
    changes = verdict_changes({"zdt1": rows}, {"zdt1": other}).set_index("side")
    assert changes.loc["equal evaluations", "new_best"] == runner_up
    assert changes.loc["equal evaluations", "changed"].startswith("best")
    assert changes.loc["equal time", "changed"] == ""


def test_the_old_module_forwards_its_tables_with_a_warning() -> None:
    import importlib
    import sys

    sys.modules.pop("benchmark.studies.comparison", None)
    with pytest.warns(DeprecationWarning, match="import benchmark.analysis.comparison"):
        old = importlib.import_module("benchmark.studies.comparison")
    assert old.comparison_table is comparison_table and old.timed_runs is timed_runs
