"""Every optimiser at equal evaluations and at equal wall time (docs/comparison.md).

A comparison at equal *evaluations* is the report's summary: the hypervolume of each run's
final archive. A comparison at equal *time* asks what each optimiser had found after the
seconds a pace-setting optimiser (NSGA-II by default) needs for the whole budget: per problem
the time ``T`` is the median over the pace-setter's runs of the seconds from the optimiser's
start to the end of its last batch, and each run is read at ``T`` from its batch log (the
evaluations of the batches that ended by then, and the archive after them). The budget stays
a cap: a run that spent it before ``T`` keeps its final archive. The hypervolumes are the
report's (normalised by each problem's reference set, reference point 1.1), and the statistics
are :func:`~benchmark.analysis.statistics.summary_table`'s (Mann–Whitney U against the best
median with Holm's correction, Vargha–Delaney A12), so the two tables read alike.

Times are seconds on the machine that ran the campaign: their ratios hold for that machine,
their values do not travel.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..analysis.statistics import summary_table

if TYPE_CHECKING:
    from ..results import Results

__all__ = ["comparison_table", "equal_time_tidy", "pace_seconds", "run_seconds"]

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
    that ended within that problem's time), ``evaluations`` (how many that was). Runs that
    raised count as an empty archive (hypervolume 0)."""
    rows = []
    for run in results.runs:
        problem = run.config.problem.label
        if problem not in seconds:
            continue
        trace = results.trace(run.key)
        done = trace.evaluations_by([seconds[problem]])
        if np.isnan(done).any():
            raise ValueError(
                f"run {run.key} ({run.config.algorithm.label} on {problem}) has no batch log "
                "(stored before format 3); re-run it for a comparison at equal time"
            )
        hv = trace.reference_hv - float(trace.gap(done)[0])
        rows.append(
            (problem, run.config.algorithm.label, run.config.seed_index, "hv", hv, float(done[0]))
        )
    for cfg in results.failed:
        if cfg.problem.label in seconds:
            rows.append((cfg.problem.label, cfg.algorithm.label, cfg.seed_index, "hv", 0.0, 0.0))
    return pd.DataFrame(
        rows, columns=["problem", "algorithm", "seed", "indicator", "value", "evaluations"]
    )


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
