"""Summary statistics: undefined values count as the worst, against hand-computed cases and scipy."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from benchmark.analysis.statistics import (
    COLUMNS,
    PAIRED,
    UNPAIRED,
    a12,
    holm,
    paired_p,
    summary_table,
)

NAN, INF = float("nan"), float("inf")


def tidy_of(
    values: dict[str, list[float]], indicator: str, problem: str = "p", paired: bool = True
) -> pd.DataFrame:
    """Tidy rows for one problem and indicator, seeds 0, 1, ... per algorithm (``paired``),
    or seeds of their own: 0, 1, ... for the first, 100, 101, ... for the second, and so on."""
    rows = [
        (problem, alg, seed + (0 if paired else 100 * i), indicator, v)
        for i, (alg, vals) in enumerate(values.items())
        for seed, v in enumerate(vals)
    ]
    return pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])


def by_alg(summary: pd.DataFrame) -> pd.DataFrame:
    return summary.set_index("algorithm")


# "flaky" fails (NaN) on seeds 0..7 and is excellent on seeds 8, 9; "steady" is middling always.
FLAKY_LOW = [NAN] * 8 + [0.1, 0.1]
FLAKY_HIGH = [NAN] * 8 + [0.9, 0.9]
STEADY = [0.5] * 10


def test_summary_has_the_documented_columns_in_the_documented_order() -> None:
    summary = summary_table(tidy_of({"a": [0.1, 0.2], "b": [0.3, NAN]}, "hv"), {"hv": True})
    assert list(summary.columns) == COLUMNS
    # the keys first, in the order the rows are sorted by (see the sorting test below)
    assert COLUMNS[:3] == ["problem", "indicator", "algorithm"]
    # every other column is explained in summary_table's docstring, in the table's order, so
    # a column added, dropped or moved without its documentation fails here
    doc = summary_table.__doc__ or ""
    assert "(problem, indicator, algorithm)" in doc
    positions = [doc.find(f"``{name}``") for name in COLUMNS[3:]]
    assert -1 not in positions, [n for n, p in zip(COLUMNS[3:], positions, strict=True) if p < 0]
    assert positions == sorted(positions)
    # and every one of them holds what the other tests check, not a placeholder
    assert summary[COLUMNS[3:]].notna().any().all()


def test_mostly_failing_algorithm_is_not_best_when_lower_is_better() -> None:
    # the old rule (NaN dropped) sees flaky's median 0.1 < 0.5 and calls it best
    assert np.nanmedian(FLAKY_LOW) < np.median(STEADY)
    summary = summary_table(
        tidy_of({"flaky": FLAKY_LOW, "steady": STEADY}, "gspread"), {"gspread": False}
    )
    assert list(summary.columns) == COLUMNS
    s = by_alg(summary)
    assert (s["best"] == "steady").all()
    assert s.loc["flaky", "n"] == 10 and s.loc["flaky", "n_undefined"] == 8
    assert s.loc["steady", "n_undefined"] == 0
    # flaky sorted: 0.1, 0.1, inf × 8 -> the middle two (5th, 6th) are inf
    assert s.loc["flaky", "median"] == INF
    assert s.loc["steady", "median"] == 0.5
    # 10 × 10 = 100 pairs; flaky better (0.1 < 0.5) in 2 × 10 = 20 of them, worse
    # (inf > 0.5) in the other 8 × 10 = 80, no ties -> A12 = 20 / 100 = 0.2
    assert s.loc["flaky", "a12"] == pytest.approx(0.2)
    assert np.isnan(s.loc["steady", "a12"]) and np.isnan(s.loc["steady", "p_holm"])
    # seeds 0..7: steady 1, flaky 2; seeds 8, 9: flaky 1, steady 2
    # -> flaky (8·2 + 2·1) / 10 = 1.8, steady (8·1 + 2·2) / 10 = 1.2
    assert s.loc["flaky", "friedman_rank"] == pytest.approx(1.8)
    assert s.loc["steady", "friedman_rank"] == pytest.approx(1.2)
    assert s.loc["flaky", "mean"] == INF and s.loc["flaky", "iqr"] == INF


def test_nan_counts_as_minus_inf_when_higher_is_better() -> None:
    assert np.nanmedian(FLAKY_HIGH) > np.median(STEADY)  # the old rule's winner: flaky
    values = {"flaky": FLAKY_HIGH, "steady": STEADY}
    s = by_alg(summary_table(tidy_of(values, "hv"), {"hv": True}))
    assert (s["best"] == "steady").all()
    assert s.loc["flaky", "median"] == -INF and s.loc["flaky", "mean"] == -INF
    assert s.loc["flaky", "n_undefined"] == 8
    assert s.loc["flaky", "a12"] == pytest.approx(0.2)  # as above, 20 of 100 pairs
    # counting NaN as +inf instead would have made flaky the best
    as_plus_inf = {"flaky": [INF] * 8 + [0.9, 0.9], "steady": STEADY}
    assert (summary_table(tidy_of(as_plus_inf, "hv"), {"hv": True})["best"] == "flaky").all()


@pytest.mark.parametrize(("higher", "worst"), [(True, -INF), (False, INF)])
def test_nan_and_the_worst_infinity_give_the_same_table(higher: bool, worst: float) -> None:
    values = {"a": [NAN, 0.3, 0.7, NAN, 0.2], "b": [0.4, NAN, 0.6, 0.5, 0.1], "c": [0.5] * 5}
    explicit = {k: [worst if np.isnan(v) else v for v in vs] for k, vs in values.items()}
    direction = {"ind": higher}
    pd.testing.assert_frame_equal(
        summary_table(tidy_of(values, "ind"), direction),
        summary_table(tidy_of(explicit, "ind"), direction),
    )


def test_a12_and_holm_by_hand() -> None:
    assert a12(np.array([3.0, 4.0]), np.array([1.0, 2.0]), higher_is_better=True) == 1.0
    assert a12(np.array([1.0, 2.0]), np.array([1.0, 2.0]), higher_is_better=True) == 0.5
    # pairs: (1,1) tie, (1,3) worse, (2,1) better, (2,3) worse -> (1 + 0.5) / 4
    assert a12([1.0, 2.0], [1.0, 3.0], higher_is_better=True) == pytest.approx(0.375)
    assert a12([1.0, 2.0], [1.0, 3.0], higher_is_better=False) == pytest.approx(0.625)
    # NaN is the worst: higher -> (−inf, 1) against 0.5: loses, wins -> 1 / 2
    assert a12([NAN, 1.0], [0.5], higher_is_better=True) == 0.5
    # lower -> (+inf, 1) against 0.5: loses twice -> 0
    assert a12([NAN, 1.0], [0.5], higher_is_better=False) == 0.0
    # NaN against NaN and inf against inf are ties
    assert a12([NAN], [NAN], higher_is_better=False) == 0.5
    assert a12([INF, 0.0], [INF], higher_is_better=False) == pytest.approx(0.75)
    # sorted 0.01, 0.03, 0.04: 3·0.01, 2·0.03, max(0.06, 1·0.04)
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    # sorted 0.01, 0.04: 2·0.01 = 0.02, then max(0.02, 0.04); capped at 1
    np.testing.assert_allclose(holm([0.04, 0.01]), [0.04, 0.02])
    np.testing.assert_allclose(holm([0.6, 0.7]), [1.0, 1.0])


def test_friedman_ranks_and_best_by_direction() -> None:
    values = {"a": [0.9, 0.8, 0.7], "b": [0.5, 0.85, 0.6], "c": [0.1, 0.2, 0.3]}
    tidy = pd.concat(
        [
            tidy_of(values, "hv"),
            tidy_of({k: [1 - v for v in vs] for k, vs in values.items()}, "igd_plus"),
        ]
    )
    summary = summary_table(tidy, {"hv": True, "igd_plus": False})
    assert list(summary.columns) == COLUMNS
    assert list(zip(summary.indicator, summary.algorithm, strict=True)) == [
        (i, a) for i in ("hv", "igd_plus") for a in "abc"
    ]
    s = summary.set_index(["indicator", "algorithm"])
    # per seed ranks for hv: (1,2,3), (2,1,3), (1,2,3) -> a 4/3, b 5/3, c 3
    assert s.loc[("hv", "a"), "friedman_rank"] == pytest.approx(4 / 3)
    assert s.loc[("hv", "b"), "friedman_rank"] == pytest.approx(5 / 3)
    assert s.loc[("hv", "c"), "friedman_rank"] == pytest.approx(3)
    assert s.loc[("hv", "c"), "best"] == "a" and s.loc[("igd_plus", "c"), "best"] == "a"
    assert s.loc[("igd_plus", "a"), "friedman_rank"] == pytest.approx(4 / 3)


def test_friedman_ranks_with_undefined_values_and_unshared_seeds() -> None:
    # lower is better; seed 3 exists for "a" only, so only seeds 0..2 are ranked
    values = {"a": [NAN, 0.2, 0.3, 0.0], "b": [0.5, NAN, 0.1], "c": [0.4, NAN, 0.2]}
    s = by_alg(summary_table(tidy_of(values, "igd_plus"), {"igd_plus": False}))
    # seed 0: a inf, b 0.5, c 0.4 -> a 3, b 2, c 1
    # seed 1: a 0.2, b inf, c inf -> a 1, b and c tie for 2, 3 -> 2.5 each
    # seed 2: a 0.3, b 0.1, c 0.2 -> a 3, b 1, c 2
    assert s.loc["a", "friedman_rank"] == pytest.approx((3 + 1 + 3) / 3)
    assert s.loc["b", "friedman_rank"] == pytest.approx((2 + 2.5 + 1) / 3)
    assert s.loc["c", "friedman_rank"] == pytest.approx((1 + 2.5 + 2) / 3)
    # medians: a (0.0, 0.2, 0.3, inf) -> 0.25; b (0.1, 0.5, inf) -> 0.5; c (0.2, 0.4, inf) -> 0.4
    assert s.loc["a", "median"] == pytest.approx(0.25) and (s["best"] == "a").all()
    assert list(s["n"]) == [4, 3, 3] and list(s["n_undefined"]) == [1, 1, 1]


def test_a_single_algorithm_has_no_comparisons() -> None:
    s = by_alg(summary_table(tidy_of({"only": [0.1, NAN]}, "gspread"), {"gspread": False}))
    assert s.loc["only", "best"] == "only" and s.loc["only", "median"] == INF
    assert np.isnan(s.loc["only", ["p_holm", "a12", "friedman_rank"]].astype(float)).all()


@pytest.mark.parametrize(
    ("higher", "x", "y"),
    [
        # ties among the infinities: scipy's normal approximation with tie correction
        (False, [INF, INF, 0.2, 0.3, 0.4], [0.25, 0.35, 0.1, 0.5, 0.6]),
        # no ties, small samples: scipy's exact distribution
        (False, [INF, 0.2, 0.3], [0.1, 0.25, 0.28, 0.5]),
        # NaN and −inf both worst when higher is better; +inf better than everything
        (True, [NAN, -INF, 0.5, 0.6, INF], [0.55, 0.65, 0.7, 0.8, 0.45, 0.75]),
    ],
)
def test_rank_sum_p_value_on_infinite_data_is_scipys_on_finite_extremes(
    higher: bool, x: list[float], y: list[float]
) -> None:
    s = by_alg(summary_table(tidy_of({"x": x, "y": y}, "ind", paired=False), {"ind": higher}))
    assert (s["best"] == "y").all() and s.loc["x", "test"] == UNPAIRED
    worst = -1e6 if higher else 1e6
    finite_x = [worst if np.isnan(v) else float(np.clip(v, -1e6, 1e6)) for v in x]
    expected = stats.mannwhitneyu(finite_x, y, alternative="two-sided").pvalue
    assert np.isfinite(s.loc["x", "p_holm"])
    assert s.loc["x", "p_holm"] == pytest.approx(expected, rel=1e-12)


def test_shared_seeds_are_tested_in_pairs_exactly_as_scipys_wilcoxon() -> None:
    rng = np.random.default_rng(7)
    best = rng.normal(1.0, 0.1, 10)
    other = best + rng.normal(-0.05, 0.05, 10)  # paired: each seed's values move together
    s = by_alg(summary_table(tidy_of({"a": list(best), "b": list(other)}, "hv"), {"hv": True}))
    assert (s["best"] == "a").all() and s.loc["b", "test"] == PAIRED
    assert s.loc["b", "p_holm"] == stats.wilcoxon(other, best).pvalue  # one comparison: no Holm
    # the pairing matters: the same values unpaired are not separated
    unpaired = by_alg(
        summary_table(
            tidy_of({"a": list(best), "b": list(other)}, "hv", paired=False), {"hv": True}
        )
    )
    assert unpaired.loc["b", "test"] == UNPAIRED
    assert unpaired.loc["b", "p_holm"] > 0.05 > s.loc["b", "p_holm"]


def test_paired_tests_against_the_best_are_holm_corrected_in_seed_order() -> None:
    rng = np.random.default_rng(3)
    best = rng.normal(1.0, 0.1, 8)
    b, c = best - rng.uniform(0.01, 0.05, 8), best - rng.normal(0.0, 0.05, 8)
    tidy = tidy_of({"a": list(best), "b": list(b), "c": list(c)}, "hv")
    shuffled = tidy.sample(frac=1.0, random_state=1)  # the pairs are found by seed, not by row
    s = by_alg(summary_table(shuffled, {"hv": True}))
    raw = [stats.wilcoxon(b, best).pvalue, stats.wilcoxon(c, best).pvalue]
    assert list(s.loc[["b", "c"], "p_holm"]) == pytest.approx(holm(raw), rel=1e-15)


@pytest.mark.parametrize(
    ("x", "y"),
    [
        ([INF, 0.2, 0.3, 0.4, INF, 0.1], [0.25, 0.35, 0.1, 0.5, 0.6, 0.05]),
        ([INF, INF, 0.3, 0.4], [INF, 0.2, 0.1, 0.6]),  # (inf, inf) is a tie: dropped
    ],
)
def test_paired_p_with_infinities_is_scipys_on_finite_extremes(
    x: list[float], y: list[float]
) -> None:
    # an infinite difference is larger than every finite one, and infinite ones are one size
    d = [
        0.0 if a == b else (1e6 if a == INF else -1e6 if b == INF else a - b)
        for a, b in zip(x, y, strict=True)
    ]
    assert paired_p(np.array(x), np.array(y)) == pytest.approx(stats.wilcoxon(d).pvalue, rel=1e-12)
    assert paired_p(np.array(x), np.array(x)) == 1.0
    with pytest.raises(ValueError, match="one shape"):
        paired_p(np.array(x), np.array(y[:-1]))


def test_identical_samples_have_p_one() -> None:
    s = by_alg(
        summary_table(tidy_of({"a": [INF] * 3, "b": [NAN] * 3}, "igd_plus"), {"igd_plus": False})
    )
    assert (s["best"] == "a").all()  # a tie on the median, broken by name
    assert s.loc["b", "p_holm"] == 1.0 and s.loc["b", "a12"] == 0.5
    assert list(s["n_undefined"]) == [3, 3] and (s["iqr"] == INF).all()


def test_spread_and_mean_with_an_infinite_value_are_not_finite() -> None:
    values = {"a": [0.1, 0.2, 0.3, INF], "b": [0.5, 0.5, 0.5, 0.5]}
    a = by_alg(summary_table(tidy_of(values, "igd_plus"), {"igd_plus": False})).loc["a"]
    finite = np.array(values["a"][:3])
    # what dropping the infinity would have reported, all finite
    assert np.isfinite([np.mean(finite), np.subtract(*np.percentile(finite, [75, 25]))]).all()
    # q1 = 0.175, q3 lies between 0.3 and inf -> inf
    assert a["iqr"] == INF and a["mean"] == INF and not np.isfinite(a["std"])
    assert a["median"] == pytest.approx(0.25) and a["n_undefined"] == 1

    higher = {"a": [-INF, 0.5, 0.6, 0.7], "b": [0.5, 0.5, 0.5, 0.5]}
    a = by_alg(summary_table(tidy_of(higher, "hv"), {"hv": True})).loc["a"]
    # q1 lies between −inf and 0.5 -> −inf, q3 = 0.625 -> iqr inf
    assert a["iqr"] == INF and a["mean"] == -INF and not np.isfinite(a["std"])


def test_rows_are_sorted_and_every_indicator_needs_a_direction() -> None:
    tidy = pd.concat(
        [
            tidy_of({"z": [1.0], "a": [2.0]}, "igd_plus", problem="q"),
            tidy_of({"m": [1.0]}, "hv", problem="p"),
        ]
    )
    summary = summary_table(tidy, {"hv": True, "igd_plus": False})
    assert list(zip(summary.problem, summary.indicator, summary.algorithm, strict=True)) == [
        ("p", "hv", "m"),
        ("q", "igd_plus", "a"),
        ("q", "igd_plus", "z"),
    ]
    with pytest.raises(KeyError, match="igd_plus"):
        summary_table(tidy, {"hv": True})
