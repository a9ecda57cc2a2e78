"""Rankings across problems: Friedman's test over problems with the Nemenyi post-hoc test and
the critical-difference diagram (Demšar, JMLR 7, 2006).

The blocks are the problems (suite instances, test problems), the treatments the optimisers,
and each optimiser's score on a problem is its median of the indicator over the seeds (NaN,
an undefined value, counts as the worst, as everywhere in :mod:`~.statistics`). Ranks are
taken per problem with ties averaged, rank 1 = best. Friedman's χ² is SciPy's; the pairwise
Nemenyi p-values (two-sided, from the studentized range) are scikit-posthocs'; the critical
difference is CD = q_α · √(k(k+1)/(6n)), with q_α the studentized-range quantile over √2, and
the diagram joins the optimisers that the Nemenyi test cannot separate at ``alpha``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy import stats


@dataclass(frozen=True)
class Ranking:
    """Friedman's test and the Nemenyi post-hoc of one indicator over ``n`` problems and ``k``
    optimisers: ``ranks`` (the mean rank per optimiser, best first), ``statistic`` and
    ``p_value`` (Friedman's χ² and its p), ``pairwise`` (k×k Nemenyi p-values), ``cd`` (the
    critical difference at ``alpha``) and ``scores`` (problems × optimisers, the medians)."""

    indicator: str
    ranks: pd.Series
    statistic: float
    p_value: float
    pairwise: pd.DataFrame
    cd: float
    alpha: float
    scores: pd.DataFrame

    @property
    def n_problems(self) -> int:
        return len(self.scores)

    def table(self) -> pd.DataFrame:
        """One row per optimiser, best first: mean rank, and the optimisers within the
        critical difference of it (not separated by the Nemenyi test at ``alpha``)."""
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
            critical_difference=self.cd,
            n_problems=self.n_problems,
        )
        return out


def critical_difference(k: int, n: int, alpha: float = 0.05) -> float:
    """Nemenyi's critical difference of mean ranks for ``k`` treatments over ``n`` blocks."""
    q = stats.studentized_range.ppf(1 - alpha, k, np.inf) / math.sqrt(2)
    return float(q * math.sqrt(k * (k + 1) / (6 * n)))


def rank_across_problems(
    summary: pd.DataFrame, indicator: str, higher_is_better: bool, alpha: float = 0.05
) -> Ranking:
    """The :class:`Ranking` of ``indicator`` from a summary (``Results.summary()``); raises
    ``ValueError`` with fewer than 2 problems or 3 optimisers, or when an optimiser is missing
    on some problem (Friedman's test needs complete blocks)."""
    if not 0 < alpha < 1:
        raise ValueError(f"alpha={alpha!r} is not allowed; it must be in (0, 1), e.g. 0.05")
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
    import scikit_posthocs as sp

    pairwise = sp.posthoc_nemenyi_friedman(signed.to_numpy())
    pairwise.index = pairwise.columns = signed.columns
    mean = ranks.mean(axis=0).sort_values()
    return Ranking(
        indicator=indicator,
        ranks=mean,
        statistic=float(statistic),
        p_value=float(p_value),
        pairwise=pairwise.loc[mean.index, mean.index],
        cd=critical_difference(scores.shape[1], scores.shape[0], alpha),
        alpha=alpha,
        scores=scores,
    )


def plot_cd(ranking: Ranking) -> Figure:
    """The critical-difference diagram of ``ranking``: mean ranks on an axis, bars joining
    the optimisers the Nemenyi test cannot separate."""
    import scikit_posthocs as sp

    fig = Figure(figsize=(7.0, 0.5 + 0.35 * len(ranking.ranks)), layout="constrained")
    ax = fig.add_subplot()
    sp.critical_difference_diagram(ranking.ranks, ranking.pairwise, alpha=ranking.alpha, ax=ax)
    ax.set_title(
        f"{ranking.indicator}: mean rank over {ranking.n_problems} problems (Friedman p = "
        f"{ranking.p_value:.2g}; bars: not separated by Nemenyi at α = {ranking.alpha:g}; "
        f"CD = {ranking.cd:.2f})",
        fontsize=8,
    )
    return fig
