"""Rankings across problems: Friedman's omnibus test over the problems, then pairwise
Wilcoxon signed-rank tests with Holm's correction, and the critical-difference diagram drawn
from those pairwise decisions.

The blocks are the problems (suite instances, test problems), the treatments the optimisers,
and each optimiser's score on a problem is its median of the indicator over the seeds (NaN,
an undefined value, counts as the worst, as everywhere in :mod:`~.statistics`). Ranks are
taken per problem with ties averaged, rank 1 = best; Friedman's χ² is SciPy's.

Why not the Nemenyi post-hoc test on the mean ranks (Demšar, JMLR 7, 2006): whether it
separates optimisers A and B depends on the mean ranks, and so on which *other* optimisers are
in the pool: adding or removing a third can reverse the A-B decision. Benavoli, Corani and
Mangili (JMLR 17, 2016) recommend instead a Wilcoxon signed-rank test of each pair over the
problems (``scipy.stats.wilcoxon`` with its defaults, on the two optimisers' medians, paired by
problem), Holm-corrected over the k(k−1)/2 pairs; each decision then uses the two optimisers'
own scores only. The diagram's bars join the optimisers those tests do not separate at
``alpha`` (as autorank draws them); "not separated" is absence of evidence, not equivalence.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from .statistics import ALPHA, holm, paired_p

#: how the pairs are tested, for captions
PAIRWISE_TEST = "pairwise Wilcoxon signed-rank tests over the problems, Holm-corrected"


@dataclass(frozen=True)
class Ranking:
    """Friedman's test and the pairwise tests of one indicator over ``n`` problems and ``k``
    optimisers: ``ranks`` (the mean rank per optimiser, best first), ``statistic`` and
    ``p_value`` (Friedman's χ² and its p), ``pairwise`` (k×k Holm-adjusted Wilcoxon
    signed-rank p-values, 1 on the diagonal, in the order of ``ranks``) and ``scores``
    (problems × optimisers, the medians)."""

    indicator: str
    ranks: pd.Series
    statistic: float
    p_value: float
    pairwise: pd.DataFrame
    alpha: float
    scores: pd.DataFrame

    @property
    def n_problems(self) -> int:
        return len(self.scores)

    def table(self) -> pd.DataFrame:
        """One row per optimiser, best first: mean rank, and the optimisers the pairwise
        tests do not separate from it at ``alpha``."""
        rows = []
        for name, rank in self.ranks.items():
            tied = [
                o for o in self.ranks.index if o != name and self.pairwise.at[name, o] >= self.alpha
            ]
            rows.append(
                {"algorithm": name, "mean_rank": float(rank), "not_separated_from": ", ".join(tied)}
            )
        out = pd.DataFrame(rows)
        out.attrs.update(
            indicator=self.indicator,
            friedman_statistic=self.statistic,
            friedman_p=self.p_value,
            pairwise_test=PAIRWISE_TEST,
            alpha=self.alpha,
            n_problems=self.n_problems,
        )
        return out


def pairwise_wilcoxon_holm(scores: pd.DataFrame) -> pd.DataFrame:
    """Holm-adjusted two-sided Wilcoxon signed-rank p-values of every pair of columns of
    ``scores`` (blocks × treatments, the pairs matched by row; ±inf allowed), as a symmetric
    treatments × treatments frame with 1 on the diagonal."""
    names = list(scores.columns)
    pairs = list(itertools.combinations(range(len(names)), 2))
    values = scores.to_numpy(dtype=float)
    raw = [paired_p(values[:, i], values[:, j]) for i, j in pairs]
    out = np.ones((len(names), len(names)))
    for (i, j), p in zip(pairs, holm(raw), strict=True):
        out[i, j] = out[j, i] = p
    return pd.DataFrame(out, index=names, columns=names)


def rank_across_problems(
    summary: pd.DataFrame, indicator: str, higher_is_better: bool, alpha: float = ALPHA
) -> Ranking:
    """The :class:`Ranking` of ``indicator`` from a summary (``Results.summary()``); raises
    ``ValueError`` with fewer than 2 problems or 3 optimisers, or when an optimiser is missing
    on some problem (Friedman's test needs complete blocks)."""
    if not 0 < alpha < 1:
        raise ValueError(f"alpha={alpha!r} is not allowed; it must be in (0, 1), e.g. {ALPHA}")
    part = summary[summary.indicator == indicator]
    scores = part.pivot(index="problem", columns="algorithm", values="median")
    if scores.shape[0] < 2 or scores.shape[1] < 3:
        raise ValueError(
            f"a ranking across problems needs at least 2 problems and 3 optimisers; the "
            f"{indicator!r} rows have {scores.shape[0]} and {scores.shape[1]}"
        )
    runs = part.groupby("algorithm")["problem"].nunique()
    incomplete = sorted(runs.index[runs < scores.shape[0]])
    if incomplete:
        raise ValueError(
            f"optimiser(s) {', '.join(incomplete)} did not run every problem; Friedman's test "
            "needs each optimiser on each problem"
        )
    worst = -np.inf if higher_is_better else np.inf
    filled = scores.fillna(worst)
    signed = -filled if higher_is_better else filled  # rank 1 = best
    ranks = signed.rank(axis=1, method="average")
    statistic, p_value = stats.friedmanchisquare(*(signed[c].to_numpy() for c in signed.columns))
    pairwise = pairwise_wilcoxon_holm(filled)
    mean = ranks.mean(axis=0).sort_values()
    return Ranking(
        indicator=indicator,
        ranks=mean,
        statistic=float(statistic),
        p_value=float(p_value),
        pairwise=pairwise.loc[mean.index, mean.index],
        alpha=alpha,
        scores=scores,
    )
