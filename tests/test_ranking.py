"""Rankings across problems, checked against the textbook formulas: Friedman's χ² from the
mean ranks (Demšar 2006), each pair's p from SciPy's Wilcoxon signed-rank test on the two
optimisers' medians over the problems, Holm-corrected over the pairs (Benavoli et al. 2016)."""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from benchmark.analysis.ranking import rank_across_problems
from benchmark.analysis.statistics import holm, summary_table
from benchmark.figures.ranking import cd_figure as plot_cd


def _summary(n_problems: int = 12, seed: int = 0) -> pd.DataFrame:
    """a ≻ b ≻ c ≻ d on average, with noise that reorders them on some problems."""
    rng = np.random.default_rng(seed)
    centres = {"a": 1.0, "b": 0.9, "c": 0.85, "d": 0.5}
    rows = []
    for p in range(n_problems):
        shift = rng.normal(0, 0.08, len(centres))
        for (name, centre), s in zip(centres.items(), shift, strict=True):
            for k, v in enumerate(centre + s + rng.uniform(-0.01, 0.01, 5)):
                rows.append((f"p{p}", name, k, "hv", float(v)))
    tidy = pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])
    return summary_table(tidy, {"hv": True})


def test_friedman_and_nemenyi_match_the_formulas():
    summary = _summary()
    r = rank_across_problems(summary, "hv", higher_is_better=True)
    n, k = 12, 4
    medians = summary.pivot(index="problem", columns="algorithm", values="median")
    ranks = (-medians).rank(axis=1).mean(axis=0)  # rank 1 = the highest median
    assert r.ranks.index[0] == "a" and r.ranks.index[-1] == "d"
    np.testing.assert_allclose(r.ranks.sort_index(), ranks.sort_index())
    chi2 = 12 * n / (k * (k + 1)) * (float((ranks**2).sum()) - k * (k + 1) ** 2 / 4)
    assert r.statistic == pytest.approx(chi2, rel=1e-12)
    assert r.p_value == pytest.approx(stats.chi2.sf(chi2, k - 1), rel=1e-9)
    pairs = list(itertools.combinations(sorted(ranks.index), 2))
    raw = [stats.wilcoxon(medians[i], medians[j]).pvalue for i, j in pairs]
    for (i, j), p in zip(pairs, holm(raw), strict=True):
        assert r.pairwise.at[i, j] == r.pairwise.at[j, i] == pytest.approx(p, rel=1e-12)
    assert all(r.pairwise.at[i, i] == 1.0 for i in ranks.index)
    table = r.table()
    assert list(table.algorithm) == list(r.ranks.index)
    assert table.attrs["friedman_p"] == r.p_value and table.attrs["n_problems"] == n


def test_a_pairs_decision_does_not_depend_on_the_rest_of_the_pool():
    # the flaw of a post-hoc test on mean ranks: adding optimisers moves the mean ranks, and
    # with them whether two others are separated; a pairwise test sees the two alone
    summary = _summary(n_problems=15, seed=4)
    three = rank_across_problems(summary[summary.algorithm != "d"], "hv", True)
    four = rank_across_problems(summary, "hv", True)
    medians = summary.pivot(index="problem", columns="algorithm", values="median")
    p_ab = stats.wilcoxon(medians["a"], medians["b"]).pvalue
    # Holm multiplies by at most the number of pairs: 3 of them, then 6
    assert p_ab <= three.pairwise.at["a", "b"] <= 3 * p_ab
    assert p_ab <= four.pairwise.at["a", "b"] <= 6 * p_ab


def test_direction_and_bad_input():
    summary = _summary()
    flipped = summary.assign(median=-summary["median"])
    r = rank_across_problems(flipped, "hv", higher_is_better=False)
    assert r.ranks.index[0] == "a"  # lowest is best now: the same order
    with pytest.raises(ValueError, match="at least 2 problems and 3 optimisers"):
        rank_across_problems(summary[summary.algorithm.isin(["a", "b"])], "hv", True)
    gappy = summary[~((summary.algorithm == "c") & (summary.problem == "p3"))]
    with pytest.raises(ValueError, match="c did not run every problem"):
        rank_across_problems(gappy, "hv", True)
    with pytest.raises(ValueError, match=r"alpha=1\.5"):
        rank_across_problems(summary, "hv", True, alpha=1.5)
    fig = plot_cd(rank_across_problems(summary, "hv", True))
    assert "mean rank over 12 problems" in fig.axes[0].get_title()


def test_results_rank_from_the_one_indicator_as_from_the_whole_summary(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The suite-level ranking computes hv alone (no IGD+, no spreads); its table is the
    one the full summary gives."""
    import pandas as pd

    from benchmark import Experiment, open_results, run_experiment
    from benchmark.analysis.ranking import rank_across_problems

    exp = Experiment(
        name="r",
        out=tmp_path,
        problems=["zdt1", "zdt2"],
        algorithms=["nsga2", "mopso", "random"],
        seeds=3,
        budget=300,
        pop=20,
    )
    run_experiment(exp)
    fresh = open_results(tmp_path, "r")
    light = fresh.ranking()
    assert "_tables" not in fresh.__dict__  # only hv was computed, by the traces
    full = open_results(tmp_path, "r")
    tidy = full.tidy()
    want_hv = tidy[tidy.indicator == "hv"].set_index(["problem", "algorithm", "seed"]).value
    got_hv = fresh._indicator_tidy("hv").set_index(["problem", "algorithm", "seed"]).value
    pd.testing.assert_series_equal(got_hv.sort_index(), want_hv.sort_index())  # bit for bit
    want = rank_across_problems(full.summary(), "hv", True).table()
    pd.testing.assert_frame_equal(light, want)
    assert light.attrs == want.attrs
