"""Every optimiser at equal evaluations and at equal wall time (docs/comparison.md).

A comparison at equal *evaluations* is the report's summary: the hypervolume of each run's
final archive. A comparison at equal *time* asks what each optimiser had found after the
seconds a pace-setting optimiser (NSGA-II by default) needs for the whole budget: per problem
the time ``T`` is the median over the pace-setter's runs of the seconds from the optimiser's
start to the end of its last batch, and each run is read at ``T`` from its batch log (the
evaluations of the batches that ended by then, and the archive after them). The budget stays
a cap: a run that spent it before ``T`` keeps its final archive. The hypervolumes are the
report's (COCO's normalisation by each problem's reference set, the nadir as reference point),
and the statistics are :func:`~benchmark.analysis.statistics.summary_table`'s (Wilcoxon's
signed-rank test over the seed pairs against the best median with Holm's correction,
Vargha–Delaney A12), so the two tables read alike. An experiment run with a time budget
(``bench run --time-budget``) gives equal time without a pace-setter: its equal-evaluation
table is already one at equal time.

Times are seconds on the machine that ran the campaign: their ratios hold for that machine,
their values do not travel.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..analysis.ranking import PAIRWISE_TEST, rank_across_problems
from ..analysis.statistics import median_table, summary_table

if TYPE_CHECKING:
    from ..results import Results

__all__ = [
    "comparison_table",
    "equal_time_tidy",
    "pace_seconds",
    "run_seconds",
    "suite_comparison_markdown",
    "suite_comparison_table",
]

#: the optimiser whose whole-budget wall time sets the equal-time comparison by default
PACE_SETTER = "nsga2"


def run_seconds(results: Results) -> pd.DataFrame:
    """One row per run: ``problem``, ``algorithm``, ``seed``, ``seconds`` from the optimiser's
    start to the end of its last batch (NaN for a run without a batch log), ``evaluations``."""
    rows = []
    for run in results.runs:
        times = run.batch_times()
        n_eval, elapsed = (None, None) if times is None else times
        last = float(elapsed[-1]) if elapsed is not None and len(elapsed) else float("nan")
        done = float(n_eval[-1]) if n_eval is not None and len(n_eval) else float("nan")
        rows.append(
            (
                run.config.problem.label,
                run.config.algorithm.label,
                run.config.seed_index,
                last,
                done,
            )
        )
    return pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "seconds", "evaluations"])


def pace_seconds(results: Results, pace_setter: str = PACE_SETTER) -> dict[str, float]:
    """Per problem, the median whole-run seconds of ``pace_setter``'s runs there; a
    ``ValueError`` names the optimisers stored when it has no run."""
    times = run_seconds(results)
    mine = times[times.algorithm == pace_setter]
    if mine.empty:
        raise ValueError(
            f"pace_setter={pace_setter!r} has no stored run; stored optimisers: "
            f"{', '.join(sorted(set(times.algorithm)))}"
        )
    return {str(p): float(np.median(g.seconds)) for p, g in mine.groupby("problem")}


def equal_time_tidy(results: Results, seconds: Mapping[str, float]) -> pd.DataFrame:
    """One row per run on a problem of ``seconds``: ``problem``, ``algorithm``, ``seed``,
    ``indicator`` ("hv"), ``value`` (the normalised hypervolume of the archive after the batches
    that ended within that problem's time), ``evaluations`` (how many that was): the tidy form
    of :meth:`Results.at_time` that the statistics take. Runs that raised count as an empty
    archive (hypervolume 0)."""
    runs = results.at_time(seconds)
    tidy = runs[["problem", "algorithm", "seed"]].assign(indicator="hv", value=runs.hv)
    return tidy.assign(evaluations=runs.evaluations)


def comparison_table(
    results: Results,
    *,
    pace_setter: str = PACE_SETTER,
    problems: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Per problem and algorithm, side by side: at equal evaluations (``hv``, ``hv_iqr``,
    ``p_holm``, ``a12``, ``best``: the report's summary) and at equal time (``time_hv``,
    ``time_iqr``, ``time_p_holm``, ``time_a12``, ``time_best``, ``time_evaluations``: the
    median evaluations done by then), plus ``seconds`` (the problem's time) and ``run_seconds``
    (the median whole-run time of the algorithm's runs there). Sorted by problem, then by the
    equal-evaluation median, best first."""
    summary = results.summary()
    hv = summary[summary.indicator == "hv"]
    wanted = list(problems) if problems is not None else sorted(set(hv.problem))
    seconds = {p: t for p, t in pace_seconds(results, pace_setter).items() if p in wanted}
    tidy = equal_time_tidy(results, seconds)
    timed = summary_table(tidy.drop(columns="evaluations"), {"hv": True})
    done = tidy.groupby(["problem", "algorithm"])["evaluations"].median()
    whole = run_seconds(results).groupby(["problem", "algorithm"])["seconds"].median()
    left = hv[hv.problem.isin(wanted)][
        ["problem", "algorithm", "median", "iqr", "p_holm", "a12", "best"]
    ].rename(columns={"median": "hv", "iqr": "hv_iqr"})
    right = timed[["problem", "algorithm", "median", "iqr", "p_holm", "a12", "best"]].rename(
        columns={
            "median": "time_hv",
            "iqr": "time_iqr",
            "p_holm": "time_p_holm",
            "a12": "time_a12",
            "best": "time_best",
        }
    )
    table = left.merge(right, on=["problem", "algorithm"], how="left")
    index = pd.MultiIndex.from_frame(table[["problem", "algorithm"]])
    table["time_evaluations"] = done.reindex(index).to_numpy()
    table["seconds"] = table.problem.map(seconds)
    table["run_seconds"] = whole.reindex(index).to_numpy()
    return table.sort_values(["problem", "hv"], ascending=[True, False], kind="stable").reset_index(
        drop=True
    )


def comparison_markdown(table: pd.DataFrame) -> str:
    """The table of :func:`comparison_table` as one Markdown table per problem: median (IQR),
    the Holm-corrected p-value against the best ("best" in its own row) and the evaluations
    done by the equal time."""

    def p(value: float, best: bool) -> str:
        return "best" if best else ("–" if np.isnan(value) else f"{value:.2g}")

    parts = []
    for problem, block in table.groupby("problem", sort=True):
        t = float(block.seconds.iloc[0])
        parts += [
            f"**{problem}** (equal time: {t:.2f} s)",
            "",
            "| algorithm | hv at equal evaluations | p (Holm) | hv at equal time | p (Holm) "
            "| evaluations by then | seconds per run |",
            "|---|---|---|---|---|---|---|",
        ]
        for row in block.itertuples(index=False):
            parts.append(
                f"| {row.algorithm} | {row.hv:.3f} ({row.hv_iqr:.3f}) "
                f"| {p(row.p_holm, row.algorithm == row.best)} "
                f"| {row.time_hv:.3f} ({row.time_iqr:.3f}) "
                f"| {p(row.time_p_holm, row.algorithm == row.time_best)} "
                f"| {row.time_evaluations:,.0f} | {row.run_seconds:.2f} |"
            )
        parts.append("")
    return "\n".join(parts)


def suite_comparison_table(
    results: Results,
    *,
    pace_setter: str = PACE_SETTER,
    by: str = "arm",
    alpha: float = 0.05,
) -> pd.DataFrame:
    """The comparison read across a suite's instances, for every instance together
    (``group`` "all") and per value of the problem-group column ``by`` (``"arm"`` for
    ``trajectory-v1``; :meth:`Results.problem_groups`): per ``group`` and ``algorithm``,

    * ``rank`` and ``time_rank``: the mean Friedman rank over the group's instances of the
      per-instance median hypervolume at equal evaluations and at equal time (the
      pace-setter's median whole-run seconds on each instance), 1 = best;
    * ``tied`` and ``time_tied``: True when the pairwise Wilcoxon signed-rank test over the
      instances (Holm-corrected) does not separate it from the first-ranked optimiser at
      ``alpha``;
    * ``wins`` and ``time_wins``: the instances where its median is the best (ties share);
    * ``hv`` and ``time_hv``: the median over instances of the per-instance medians;
    * ``time_evaluations``: the median over instances of the evaluations done by the time;
    * ``run_seconds``: the median over instances of its median whole-run seconds;
    * ``instances``: how many instances the group has.

    The table's ``attrs`` hold, per group, Friedman's p of both
    rankings. A ``ValueError`` says what is missing when a group has fewer than 2 instances
    or an optimiser did not run on every instance."""
    summary = results.summary()
    hv = summary[summary.indicator == "hv"][["problem", "indicator", "algorithm", "median"]]
    instances = sorted(set(hv.problem))
    seconds = pace_seconds(results, pace_setter)
    tidy = equal_time_tidy(results, {p: seconds[p] for p in instances if p in seconds})
    timed = median_table(tidy.drop(columns="evaluations"), {"hv": True})
    done = tidy.groupby(["problem", "algorithm"])["evaluations"].median()
    whole = run_seconds(results).groupby(["problem", "algorithm"])["seconds"].median()
    groups = results.problem_groups().set_index("problem")
    if by not in groups.columns:
        raise ValueError(
            f"by={by!r} is not a problem-group column; the columns are "
            f"{', '.join(c for c in groups.columns if c != 'suite') or '(none)'}"
        )
    chosen: list[tuple[str, list[str]]] = [("all", instances)]
    for value in sorted({str(groups.at[p, by]) for p in instances if p in groups.index}):
        if value:
            chosen.append((f"{by} = {value}", [p for p in instances if groups.at[p, by] == value]))
    frames, attrs = [], {}
    for name, members in chosen:
        part = {}
        for side, medians in (("", hv), ("time_", timed)):
            block = medians[medians.problem.isin(members)]
            ranking = rank_across_problems(block, "hv", True, alpha)
            scores = ranking.scores
            best = scores.eq(scores.max(axis=1), axis=0)
            wins = best.div(best.sum(axis=1), axis=0).sum(axis=0)
            first = str(ranking.ranks.index[0])
            part[f"{side}rank"] = ranking.ranks
            part[f"{side}tied"] = pd.Series(
                {
                    a: a == first or ranking.pairwise.at[first, a] >= alpha
                    for a in ranking.ranks.index
                }
            )
            part[f"{side}wins"] = wins
            part[f"{side}hv"] = scores.median(axis=0)
            attrs[f"{name}: {side}friedman_p"] = ranking.p_value
        frame = pd.DataFrame(part)
        inside = done.index.get_level_values("problem").isin(members)
        frame["time_evaluations"] = done[inside].groupby(level="algorithm").median()
        inside = whole.index.get_level_values("problem").isin(members)
        frame["run_seconds"] = whole[inside].groupby(level="algorithm").median()
        frame["instances"] = len(members)
        frames.append(frame.rename_axis("algorithm").reset_index().assign(group=name))
    table = pd.concat(frames, ignore_index=True)
    order = ["group", "algorithm", "rank", "tied", "wins", "hv", "time_rank", "time_tied"]
    order += ["time_wins", "time_hv", "time_evaluations", "run_seconds", "instances"]
    table = table[order].sort_values(["group", "rank"], kind="stable").reset_index(drop=True)
    table.attrs.update(attrs, alpha=alpha, pace_setter=pace_setter)
    return table


def suite_comparison_markdown(table: pd.DataFrame) -> str:
    """The table of :func:`suite_comparison_table` as one Markdown table per group: mean
    rank (a "*" marks the optimisers the pairwise tests do not separate from the first), instances won and the
    median hypervolume, at equal evaluations and at equal time, then the evaluations done by
    the equal time and the seconds per run."""

    def mark(rank: float, tied: bool) -> str:
        return f"{rank:.2f}{' *' if tied else ''}"

    parts = []
    for group, block in table.groupby("group", sort=False):
        a = table.attrs
        parts += [
            f"**{group}** ({int(block.instances.iloc[0])} instances; Friedman p = "
            f"{a.get(f'{group}: friedman_p', float('nan')):.2g} at equal evaluations, "
            f"{a.get(f'{group}: time_friedman_p', float('nan')):.2g} at equal time; * = not "
            f"separated from the first by {PAIRWISE_TEST})",
            "",
            "| algorithm | mean rank, equal evaluations | instances won | median hv "
            "| mean rank, equal time | instances won | median hv | evaluations by then "
            "| seconds per run |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for row in block.itertuples(index=False):
            parts.append(
                f"| {row.algorithm} | {mark(row.rank, row.tied)} | {row.wins:.1f} "
                f"| {row.hv:.3f} | {mark(row.time_rank, row.time_tied)} | {row.time_wins:.1f} "
                f"| {row.time_hv:.3f} | {row.time_evaluations:,.0f} | {row.run_seconds:.2f} |"
            )
        parts.append("")
    return "\n".join(parts)
