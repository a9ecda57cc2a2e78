"""Summary statistics of indicator values over seeds (docs/spec.md §8).

One rule holds in every statistic: an *undefined* value (NaN, e.g. the generalised spread of a
front with fewer than two points) counts as the worst possible value, −inf for an indicator
where higher is better and +inf where lower is better. Infinite values are kept as they are
(they already are the worst, e.g. IGD+ = inf for an empty front). A run that fails therefore
never improves its algorithm's median, its chance of being the best, its tests or its ranks.

Per (problem, indicator) and algorithm, :func:`summary_table` reports the median, IQR, mean and
std of the values (these are ±inf or NaN when infinities are present: honest, not dropped);
against the algorithm with the best median, a two-sided test with Holm's correction over the
other algorithms and the Vargha–Delaney A12; and the Friedman average rank over the seeds all
algorithms share (rank 1 = best).

Which test: seeds are common random numbers (every optimiser's run with seed *i* starts from
the same first population and meets the same random instance draws), so when two algorithms
ran the same seeds their values are *pairs*, and the test is Wilcoxon's signed-rank test over
the seed pairs (:func:`paired_p`, ``scipy.stats.wilcoxon`` with its defaults). When the seed
lists differ (runs gathered from different experiments), there are no pairs and the test is
the Mann–Whitney U rank-sum test (:func:`unpaired_p`). The ``test`` column says which was used.
A p-value at or above the significance level means the data do not separate the two, not that
they are equivalent.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy import stats

__all__ = [
    "ALPHA",
    "COLUMNS",
    "PAIRED",
    "UNPAIRED",
    "a12",
    "holm",
    "paired_p",
    "summary_table",
    "unpaired_p",
]

#: the significance level of every verdict trajbench states (per problem against the best,
#: across problems pairwise), unless a caller passes another
ALPHA = 0.05

#: the ``test`` column's values
PAIRED = "wilcoxon"
UNPAIRED = "mann-whitney"

COLUMNS = [
    "problem",
    "indicator",
    "algorithm",
    "n",
    "n_undefined",
    "median",
    "iqr",
    "mean",
    "std",
    "best",
    "p_holm",
    "test",
    "a12",
    "friedman_rank",
]


def _worst_for_nan(values: np.ndarray | Sequence[float], higher_is_better: bool) -> np.ndarray:
    """The values as a float array with NaN replaced by the worst value (−inf or +inf)."""
    arr = np.asarray(values, dtype=float)
    return np.where(np.isnan(arr), -np.inf if higher_is_better else np.inf, arr)


def a12(
    x: np.ndarray | Sequence[float], y: np.ndarray | Sequence[float], higher_is_better: bool
) -> float:
    """Vargha–Delaney A12 of samples ``x`` (n,) and ``y`` (k,): P(x better than y) + ½ P(tie)
    over all n·k pairs, with NaN counted as the worst value."""
    xs = _worst_for_nan(x, higher_is_better).ravel()[:, None]
    ys = _worst_for_nan(y, higher_is_better).ravel()[None, :]
    # comparisons, not differences, so that inf against inf is a tie
    better = (xs > ys) if higher_is_better else (xs < ys)
    return float(better.mean() + 0.5 * (xs == ys).mean())


def holm(pvalues: Sequence[float] | np.ndarray) -> list[float]:
    """Holm's step-down adjusted p-values of a list of k p-values, in the input order."""
    p = np.asarray(pvalues, dtype=float)
    adjusted = np.empty_like(p)
    running = 0.0
    for rank, idx in enumerate(np.argsort(p, kind="stable")):
        running = max(running, min(1.0, (len(p) - rank) * p[idx]))
        adjusted[idx] = running
    return adjusted.tolist()


def test_label(tests: Iterable[str]) -> str:
    """How the p-values with these ``test`` column values were obtained, for a caption:
    e.g. ``"Holm-corrected Wilcoxon signed-rank test over the seed pairs"``."""
    used = {t for t in tests if isinstance(t, str) and t}  # the best's own row has none
    paired = "Wilcoxon signed-rank test over the seed pairs"
    if used == {UNPAIRED}:
        return "Holm-corrected Mann–Whitney test"
    if used == {PAIRED, UNPAIRED}:
        return f"Holm-corrected {paired} (Mann–Whitney where the seeds differ)"
    return f"Holm-corrected {paired}"


def paired_p(x: np.ndarray, y: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p-value of the pairs ``(x[i], y[i])`` (both (n,)):
    ``scipy.stats.wilcoxon(x, y)`` with its defaults (zero differences dropped); ±inf allowed;
    1.0 when every pair is equal."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.shape != y.shape:
        raise ValueError(f"paired samples must have one shape, got {x.shape} and {y.shape}")
    with np.errstate(invalid="ignore"):
        d = np.where(x == y, 0.0, x - y)  # a worst value on both sides (inf, inf) is a tie
    if not np.any(d):
        return 1.0
    infinite = np.isinf(d)
    if infinite.any():
        # The test depends on the signs of the differences and the ranks of their sizes only;
        # an infinite difference is the largest, so any finite value beyond the others keeps
        # both (inf − x cannot enter SciPy's arithmetic).
        big = 2.0 * (np.abs(d[~infinite]).max(initial=0.0) + 1.0)
        d = np.where(infinite, np.sign(d) * big, d)
    return float(stats.wilcoxon(d).pvalue)


def unpaired_p(x: np.ndarray, y: np.ndarray) -> float:
    """Two-sided Mann–Whitney U p-value of samples ``x`` (n,) and ``y`` (k,); ±inf allowed,
    1.0 if all values are equal."""
    return _rank_sum_p(np.asarray(x, dtype=float), np.asarray(y, dtype=float))


def _rank_sum_p(x: np.ndarray, y: np.ndarray) -> float:
    """Two-sided Mann–Whitney U p-value; ±inf allowed, 1.0 if all values are equal."""
    # The test depends only on the joint ranks, and those are finite (−inf below, +inf above
    # every finite value), so testing the ranks keeps it defined without changing U or p.
    ranks = stats.rankdata(np.r_[x, y])
    if np.ptp(ranks) == 0:
        return 1.0
    return float(
        stats.mannwhitneyu(ranks[: len(x)], ranks[len(x) :], alternative="two-sided").pvalue
    )


def _test_against(x: pd.Series, best: pd.Series) -> tuple[str, float]:
    """The test of ``x`` against ``best`` (values indexed by seed) and its p-value: paired
    when both hold the same seeds (each once), else unpaired."""
    same = x.index.is_unique and best.index.is_unique and set(x.index) == set(best.index)
    if same and len(x) > 0:
        seeds = sorted(x.index)
        return PAIRED, paired_p(x.loc[seeds].to_numpy(), best.loc[seeds].to_numpy())
    return UNPAIRED, unpaired_p(x.to_numpy(), best.to_numpy())


def _iqr(values: np.ndarray) -> float:
    with np.errstate(invalid="ignore"):
        q1, q3 = np.percentile(values, [25, 75])
        spread = float(q3 - q1)
    # inf − inf (or a quartile interpolated between infinities) means unbounded, not unknown
    return float("inf") if np.isnan(spread) else spread


def _friedman_ranks(by_alg: Mapping[str, pd.Series], higher: bool) -> dict[str, float]:
    """Average rank per algorithm over the seeds all of them share; empty for one algorithm."""
    common = sorted(set.intersection(*(set(v.index) for v in by_alg.values())))
    if not common or len(by_alg) < 2:
        return {}
    names = sorted(by_alg)
    mat = np.array([[by_alg[a].loc[s] for a in names] for s in common], dtype=float)
    ranks = stats.rankdata(-mat if higher else mat, axis=1)
    return dict(zip(names, ranks.mean(axis=0).tolist(), strict=True))


def _badness(median: float, higher: bool) -> float:
    """Sort key of a median, smaller is better; a NaN median (−inf and +inf in the middle)
    sorts last."""
    if np.isnan(median):
        return float("inf")
    return -median if higher else median


def median_table(tidy: pd.DataFrame, higher_is_better: Mapping[str, bool]) -> pd.DataFrame:
    """The ``median`` column of :func:`summary_table` alone (NaN counted as the worst value),
    one row per (problem, indicator, algorithm) with columns problem, indicator, algorithm,
    median: what a ranking across problems needs, without the tests."""
    rows = []
    for (problem, indicator, algorithm), block in tidy.groupby(
        ["problem", "indicator", "algorithm"], sort=True
    ):
        worst = -np.inf if higher_is_better[indicator] else np.inf
        v = block["value"].astype(float).to_numpy()
        with np.errstate(invalid="ignore"):  # −inf and +inf in the middle: NaN median
            median = float(np.median(np.where(np.isnan(v), worst, v)))
        rows.append((problem, indicator, algorithm, median))
    return pd.DataFrame(rows, columns=["problem", "indicator", "algorithm", "median"])


def summary_table(tidy: pd.DataFrame, higher_is_better: Mapping[str, bool]) -> pd.DataFrame:
    """Statistics per problem, indicator and algorithm, NaN counted as the worst value.

    ``tidy`` has one row per run and indicator with columns problem, algorithm, seed,
    indicator, value; ``higher_is_better`` maps every indicator in it to its direction.

    Returns one row per (problem, indicator, algorithm), sorted by them, with the columns
    :data:`COLUMNS`: ``n`` runs, ``n_undefined`` runs whose value is not finite (NaN or ±inf),
    ``median``, ``iqr`` (q3 − q1; inf when the quartiles involve infinities and their difference
    is undefined), ``mean``, ``std`` (ddof 1; NaN for one run), ``best`` (the algorithm with the
    best median, ties broken by name), ``p_holm`` (two-sided test against the best,
    Holm-corrected over the other algorithms; 1.0 when both samples hold one same value),
    ``test`` (:data:`PAIRED`, Wilcoxon's signed-rank test over the seed pairs, when the
    algorithm and the best ran the same seeds, else :data:`UNPAIRED`, Mann–Whitney), ``a12``
    (Vargha–Delaney against the best) and ``friedman_rank`` (average rank over the seeds all
    algorithms share, rank 1 = best; NaN with a single algorithm). ``p_holm``, ``test`` and
    ``a12`` are NaN in the best algorithm's own row.
    """
    rows = []
    for (problem, indicator), block in tidy.groupby(["problem", "indicator"], sort=True):
        if indicator not in higher_is_better:
            raise KeyError(f"no direction given for indicator {indicator!r} in higher_is_better")
        higher = bool(higher_is_better[indicator])
        raw = {
            str(a): g.set_index("seed")["value"].astype(float)
            for a, g in block.groupby("algorithm")
        }
        by_alg = {a: v.where(v.notna(), -np.inf if higher else np.inf) for a, v in raw.items()}
        vals = {a: v.to_numpy() for a, v in by_alg.items()}
        names = sorted(vals)
        with np.errstate(invalid="ignore"):  # −inf and +inf in the middle: NaN median
            med = {a: float(np.median(vals[a])) for a in names}
        best = min(names, key=lambda a: _badness(med[a], higher))
        others = [a for a in names if a != best]
        tests = {a: _test_against(by_alg[a], by_alg[best]) for a in others}
        p_adj = dict(zip(others, holm([p for _, p in tests.values()]), strict=True))
        ranks = _friedman_ranks(by_alg, higher)
        for a in names:
            v = vals[a]
            with np.errstate(invalid="ignore"):  # inf − inf inside mean/std gives an honest NaN
                mean = float(np.mean(v))
                std = float(np.std(v, ddof=1)) if len(v) > 1 else float("nan")
            rows.append(
                {
                    "problem": problem,
                    "indicator": indicator,
                    "algorithm": a,
                    "n": len(v),
                    "n_undefined": int((~np.isfinite(raw[a].to_numpy())).sum()),
                    "median": med[a],
                    "iqr": _iqr(v),
                    "mean": mean,
                    "std": std,
                    "best": best,
                    "p_holm": p_adj.get(a, float("nan")),
                    "test": tests[a][0] if a in tests else float("nan"),
                    "a12": float("nan") if a == best else a12(v, vals[best], higher),
                    "friedman_rank": ranks.get(a, float("nan")),
                }
            )
    table = pd.DataFrame(rows, columns=COLUMNS)
    return table.sort_values(["problem", "indicator", "algorithm"], kind="stable").reset_index(
        drop=True
    )
