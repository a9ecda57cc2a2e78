"""The critical-difference diagram of a ranking across problems
(:func:`benchmark.analysis.ranking.rank_across_problems`)."""

from __future__ import annotations

from matplotlib.figure import Figure

from ..analysis.ranking import PAIRWISE_TEST, Ranking


def cd_figure(ranking: Ranking) -> Figure:
    """The critical-difference diagram of ``ranking``: mean ranks on an axis, bars joining
    the optimisers the pairwise Wilcoxon–Holm tests do not separate (as autorank draws them:
    from the pairwise decisions, not from a critical difference)."""
    import scikit_posthocs as sp

    fig = Figure(figsize=(7.0, 0.5 + 0.35 * len(ranking.ranks)), layout="constrained")
    ax = fig.add_subplot()
    sp.critical_difference_diagram(ranking.ranks, ranking.pairwise, alpha=ranking.alpha, ax=ax)
    ax.set_title(
        # two lines: on one the caption is wider than the figure and clipped at both ends
        f"{ranking.indicator}: mean rank over {ranking.n_problems} problems (Friedman p = "
        f"{ranking.p_value:.2g});\nbars: not separated by {PAIRWISE_TEST} at "
        f"α = {ranking.alpha:g}",
        fontsize=8,
    )
    return fig
