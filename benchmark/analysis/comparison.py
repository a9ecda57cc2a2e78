"""Every optimiser at equal evaluations and at equal wall time (docs/comparison.md).

Two experiments over the same problems, optimisers and seeds make a comparison. At equal
*evaluations* every run spends one evaluation budget; at equal *time* every run spends one
time budget of its own clock (``bench run --time-budget``: optimiser plus evaluations, set-up
and one-time process costs excluded; it stops at its first generation boundary past the
budget), with no evaluation cap, so no optimiser sets the pace and a fast one can use the
time a slow one cannot. Each side's numbers are the report's summary of its own experiment:
the hypervolume under COCO's normalisation by each problem's reference set, Wilcoxon's
signed-rank test over the seed pairs against the best median with Holm's correction,
Vargha–Delaney A12 (:func:`~benchmark.analysis.statistics.summary_table`), so the two sides
read alike.

Times are seconds on the machine that ran the campaign: their ratios hold for that machine,
their values do not travel.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import pandas as pd

from .ranking import rank_across_problems
from .report import indicator_summary
from .statistics import ALPHA

if TYPE_CHECKING:
    from ..results import Results

__all__ = ["comparison_table", "run_seconds", "suite_comparison_table", "timed_runs"]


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


def timed_runs(timed: Results) -> pd.DataFrame:
    """One row per run of a time-budgeted experiment: ``problem``, ``algorithm``, ``seed``,
    ``time_budget`` (s), ``clock_seconds`` (its own clock when it stopped), ``evaluations``
    and ``stopped_by``; ``ValueError`` when a run had no time budget (its equal-time reading
    would be one optimiser's pace)."""
    rec = timed.records()
    if "details.time_budget" not in rec.columns or rec["details.time_budget"].isna().any():
        missing = (
            rec if "details.time_budget" not in rec else rec[rec["details.time_budget"].isna()]
        )
        raise ValueError(
            f"{len(missing)} run(s) of the equal-time experiment have no time budget (e.g. "
            f"{missing.problem.iloc[0]}/{missing.algorithm.iloc[0]}); run it with "
            "`bench run --time-budget SECONDS` (TOML time_budget)"
        )
    return pd.DataFrame(
        {
            "problem": rec.problem,
            "algorithm": rec.algorithm,
            "seed": rec.seed,
            "time_budget": rec["details.time_budget"].astype(float),
            "clock_seconds": rec["details.clock_seconds"].astype(float),
            "evaluations": rec["counts.evaluations"].astype(float),
            "stopped_by": rec["details.stopped_by"],
        }
    )


def _hv_rows(results: Results) -> pd.DataFrame:
    """The summary's hypervolume rows, against the reference sets ``results`` uses (no other
    indicator is computed: IGD+ against a large reference set costs the most)."""
    return indicator_summary(results.runs, results.failed, ["hv"], refs=results.reference_sets())


def comparison_table(
    results: Results,
    timed: Results,
    *,
    problems: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Per problem and algorithm, side by side: at equal evaluations (``hv``, ``hv_iqr``,
    ``p_holm``, ``a12``, ``best``: the summary of ``results``) and at equal time
    (``time_hv``, ``time_iqr``, ``time_p_holm``, ``time_a12``, ``time_best``: the summary of
    ``timed``, an experiment run with a time budget; ``time_evaluations``: the median
    evaluations its runs made), plus ``seconds`` (the time budget) and ``run_seconds`` (the
    median whole-run time of the algorithm's runs at equal evaluations). Sorted by problem,
    then by the equal-evaluation median, best first."""
    hv = _hv_rows(results)
    wanted = list(problems) if problems is not None else sorted(set(hv.problem))
    clock = timed_runs(timed)
    clock = clock[clock.problem.isin(wanted)]
    done = clock.groupby(["problem", "algorithm"])["evaluations"].median()
    budget = clock.groupby("problem")["time_budget"].max()
    whole = run_seconds(results).groupby(["problem", "algorithm"])["seconds"].median()
    columns = ["problem", "algorithm", "median", "iqr", "p_holm", "a12", "best"]
    left = hv[hv.problem.isin(wanted)][columns].rename(columns={"median": "hv", "iqr": "hv_iqr"})
    right = _hv_rows(timed)[columns].rename(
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
    table["seconds"] = table.problem.map(budget)
    table["run_seconds"] = whole.reindex(index).to_numpy()
    return table.sort_values(["problem", "hv"], ascending=[True, False], kind="stable").reset_index(
        drop=True
    )


def suite_comparison_table(
    results: Results,
    timed: Results,
    *,
    by: str = "arm",
    alpha: float = ALPHA,
) -> pd.DataFrame:
    """The comparison read across a suite's instances, for every instance together
    (``group`` "all") and per value of the problem-group column ``by`` (``"arm"`` for
    ``trajectory-v1``; :meth:`Results.problem_groups`): per ``group`` and ``algorithm``,

    * ``rank`` and ``time_rank``: the mean Friedman rank over the group's instances of the
      per-instance median hypervolume at equal evaluations (``results``) and at equal time
      (``timed``, run with a time budget), 1 = best;
    * ``not_separated`` and ``time_not_separated``: True when the pairwise Wilcoxon
      signed-rank test over the instances (Holm-corrected) does not separate it from the
      first-ranked optimiser at ``alpha`` (absence of evidence, not equivalence);
    * ``wins`` and ``time_wins``: the instances where its median is the best (ties share);
    * ``hv`` and ``time_hv``: the median over instances of the per-instance medians;
    * ``time_evaluations``: the median over instances of the evaluations made in the time;
    * ``run_seconds``: the median over instances of its median whole-run seconds at equal
      evaluations;
    * ``instances``: how many instances the group has.

    The table's ``attrs`` hold, per group, Friedman's p of both rankings and the time
    budget. A ``ValueError`` says what is missing when a group has fewer than 2 instances or
    an optimiser did not run on every instance."""
    hv = _hv_rows(results)[["problem", "indicator", "algorithm", "median"]]
    instances = sorted(set(hv.problem))
    timed_hv = _hv_rows(timed)[["problem", "indicator", "algorithm", "median"]]
    clock = timed_runs(timed)
    done = clock.groupby(["problem", "algorithm"])["evaluations"].median()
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
        for side, medians in (("", hv), ("time_", timed_hv)):
            block = medians[medians.problem.isin(members)]
            ranking = rank_across_problems(block, "hv", True, alpha)
            scores = ranking.scores
            best = scores.eq(scores.max(axis=1), axis=0)
            wins = best.div(best.sum(axis=1), axis=0).sum(axis=0)
            first = str(ranking.ranks.index[0])
            part[f"{side}rank"] = ranking.ranks
            part[f"{side}not_separated"] = pd.Series(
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
    order = ["group", "algorithm", "rank", "not_separated", "wins", "hv", "time_rank"]
    order += ["time_not_separated", "time_wins", "time_hv", "time_evaluations", "run_seconds"]
    order += ["instances"]
    table = table[order].sort_values(["group", "rank"], kind="stable").reset_index(drop=True)
    table.attrs.update(attrs, alpha=alpha, time_budget=float(clock.time_budget.max()))
    return table
