"""The comparison tables of docs/comparison.md from two stored experiments, as printed.

The tables come from :mod:`benchmark.analysis.comparison`; this module prints them (one
:class:`Printed` per problem or group), compares printed verdicts with earlier ones and writes
the CSVs the docs render. Run from a checkout's root::

    bench run --config examples/comparison.toml --jobs 2        # equal evaluations
    bench run --config examples/comparison_time.toml --jobs 2   # equal time (a time budget)
    python -m studies.comparison [--out DIR] [--name comparison] [--timed comparison-time] \
        [--csv DIR]
    bench run --config examples/suite_comparison.toml --jobs 2
    bench run --config examples/suite_comparison_time.toml --jobs 2
    python -m studies.comparison --name suite-comparison --suite [--by arm]

Prints, per problem, every optimiser's hypervolume at equal evaluations (the summary of
``--name``: median (IQR), Holm-corrected Wilcoxon signed-rank p over the seed pairs against the
best) beside its hypervolume at equal time (the summary of ``--timed``, whose runs each had the
same seconds of their own clock and no evaluation cap), the evaluations it made in that time
and its own seconds per run at equal evaluations. With ``--suite`` it reads the runs across
the instances instead, for all of them and per value of ``--by`` (a suite tag): mean Friedman
rank of the per-instance medians ("*": not separated from the first by the pairwise
Wilcoxon-Holm tests), instances won and the median over instances, on both sides. ``--csv DIR``
also writes each table as a CSV there (docs/data/comparison/ for the docs:
`python studies/doc_tables.py` then renders them into the page).
"""

from __future__ import annotations

import argparse
import csv
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from benchmark import open_results
from benchmark.analysis.comparison import comparison_table, suite_comparison_table
from benchmark.analysis.ranking import PAIRWISE_TEST
from benchmark.analysis.report import plain_markdown
from benchmark.analysis.statistics import ALPHA


class Printed(NamedTuple):
    """One table as printed: the problem or group it is of (``name``), its ``title`` line and
    its ``rows`` of cells, the header first."""

    name: str
    title: str
    rows: list[list[str]]


def comparison_cells(table: pd.DataFrame) -> list[Printed]:
    """The table of :func:`comparison_table` as printed, one :class:`Printed` per problem, the
    header row first: median (IQR), the Holm-corrected p-value against the best ("best" in
    its own row), the evaluations made in the time budget and the seconds per run."""

    def p(value: float, best: bool) -> str:
        return "best" if best else ("–" if np.isnan(value) else f"{value:.2g}")

    header = ["algorithm", "hv at equal evaluations", "p (Holm)", "hv at equal time", "p (Holm)"]
    header += ["evaluations in the time", "seconds per run at equal evaluations"]
    out = []
    for problem, block in table.groupby("problem", sort=True):
        rows = [header]
        for row in block.itertuples(index=False):
            rows.append(
                [
                    str(row.algorithm),
                    f"{row.hv:.3f} ({row.hv_iqr:.3f})",
                    p(row.p_holm, row.algorithm == row.best),
                    f"{row.time_hv:.3f} ({row.time_iqr:.3f})",
                    p(row.time_p_holm, row.algorithm == row.time_best),
                    f"{row.time_evaluations:,.0f}",
                    f"{row.run_seconds:.2f}",
                ]
            )
        title = f"**{problem}** (time budget: {float(block.seconds.iloc[0]):.2f} s)"
        out.append(Printed(str(problem), title, rows))
    return out


def markdown(parts: Sequence[Printed]) -> str:
    """Printed tables as Markdown: each title, a blank line, its table, a blank line."""
    lines = []
    for _, title, rows in parts:
        lines += [title, "", plain_markdown(pd.DataFrame(rows[1:], columns=rows[0])), ""]
    return "\n".join(lines)


def comparison_markdown(table: pd.DataFrame) -> str:
    """:func:`comparison_cells` in Markdown."""
    return markdown(comparison_cells(table))


def suite_comparison_cells(table: pd.DataFrame) -> list[Printed]:
    """The table of :func:`suite_comparison_table` as printed, one :class:`Printed` per group,
    the header row first: mean rank (a "*" marks the optimisers the pairwise tests do not
    separate from the first), instances won and the median hypervolume, at equal evaluations
    and at equal time, then the evaluations made in the time and the seconds per run."""

    def mark(rank: float, together: bool) -> str:
        return f"{rank:.2f}{' *' if together else ''}"

    header = ["algorithm", "mean rank, equal evaluations", "instances won", "median hv"]
    header += ["mean rank, equal time", "instances won", "median hv", "evaluations in the time"]
    header += ["seconds per run at equal evaluations"]
    out = []
    a = table.attrs
    for group, block in table.groupby("group", sort=False):
        rows = [header]
        for row in block.itertuples(index=False):
            rows.append(
                [
                    str(row.algorithm),
                    mark(row.rank, row.not_separated),
                    f"{row.wins:.1f}",
                    f"{row.hv:.3f}",
                    mark(row.time_rank, row.time_not_separated),
                    f"{row.time_wins:.1f}",
                    f"{row.time_hv:.3f}",
                    f"{row.time_evaluations:,.0f}",
                    f"{row.run_seconds:.2f}",
                ]
            )
        title = (
            f"**{group}** ({int(block.instances.iloc[0])} instances; Friedman p = "
            f"{a.get(f'{group}: friedman_p', float('nan')):.2g} at equal evaluations, "
            f"{a.get(f'{group}: time_friedman_p', float('nan')):.2g} at equal time; * = not "
            f"separated from the first by {PAIRWISE_TEST})"
        )
        out.append(Printed(str(group), title, rows))
    return out


def suite_comparison_markdown(table: pd.DataFrame) -> str:
    """:func:`suite_comparison_cells` in Markdown."""
    return markdown(suite_comparison_cells(table))


#: the printed columns that carry a verdict, per side: (the p column of a scene's table, the
#: rank column of a suite group's table)
SIDES = {
    "equal evaluations": ("hv at equal evaluations", "mean rank, equal evaluations"),
    "equal time": ("hv at equal time", "mean rank, equal time"),
}


def printed_verdict(rows: list[list[str]], side: str, alpha: float = ALPHA) -> tuple[str, str]:
    """The verdict a printed table (header row first, as :func:`comparison_cells` or
    :func:`suite_comparison_cells` make, or a CSV of docs/data/) states on one ``side`` of
    :data:`SIDES`: the best optimiser and the top group (it and every optimiser not separated
    from it, sorted, comma-joined). A scene's table names the best in the p column after the
    side's hypervolume and separates by Holm p < ``alpha``; a suite group's table ranks by the
    side's mean-rank column (best: the lowest) and marks the top group with "*"."""
    header, body = rows[0], rows[1:]
    scene, suite = SIDES[side]
    if scene in header:
        p = header.index(scene) + 1
        best = next(r[0] for r in body if r[p] == "best")
        top = [r[0] for r in body if r[p] == "best" or (r[p] != "–" and float(r[p]) >= alpha)]
    else:
        k = header.index(suite)
        ranks = {r[0]: float(r[k].rstrip(" *")) for r in body}
        best = min(ranks, key=ranks.__getitem__)
        top = [r[0] for r in body if r[k].endswith("*")]
    return best, ", ".join(sorted(top))


def verdict_changes(
    old: Mapping[str, list[list[str]]], new: Mapping[str, list[list[str]]], alpha: float = ALPHA
) -> pd.DataFrame:
    """Per table name in both ``old`` and ``new`` (printed rows) and per side: ``table``,
    ``side``, ``old_best``, ``new_best``, ``old_top``, ``new_top`` and ``changed`` (``"best"``,
    ``"top group"``, both joined by ``", "``, or ``""``)."""
    rows = []
    for name in [n for n in old if n in new]:
        for side in SIDES:
            ob, ot = printed_verdict(old[name], side, alpha)
            nb, nt = printed_verdict(new[name], side, alpha)
            what = [w for w, same in (("best", ob == nb), ("top group", ot == nt)) if not same]
            rows.append(
                {
                    "table": name,
                    "side": side,
                    "old_best": ob,
                    "new_best": nb,
                    "old_top": ot,
                    "new_top": nt,
                    "changed": ", ".join(what),
                }
            )
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="results folder (default: the project's)")
    parser.add_argument("--name", default="comparison", help="the equal-evaluation experiment")
    parser.add_argument("--timed", default=None, help="the equal-time experiment (NAME-time)")
    parser.add_argument("--suite", action="store_true", help="read across the instances")
    parser.add_argument("--by", default="arm", help="with --suite: the tag to group by")
    parser.add_argument("--csv", type=Path, default=None, help="also write the tables here")
    parser.add_argument(
        "--old",
        type=Path,
        default=None,
        metavar="PREFIX",
        help="also print which verdicts changed against the tables PREFIX<group>.csv, e.g. "
        "docs/data/comparison/earlier-20000- (the earlier protocol's)",
    )
    args = parser.parse_args(argv)
    results = open_results(args.out, args.name)
    timed = open_results(args.out, args.timed or f"{args.name}-time")
    if args.suite:
        parts = suite_comparison_cells(suite_comparison_table(results, timed, by=args.by))
    else:
        parts = comparison_cells(comparison_table(results, timed))
    text = markdown(parts)
    print(text)
    sets = results.reference_sets().items()
    refs = sorted({r.name if args.suite else f"{p}: {r.name}" for p, r in sets})
    print(f"reference sets: {', '.join(refs)}")
    named = {_stem(part.name): part.rows for part in parts}
    if args.csv is not None:
        args.csv.mkdir(parents=True, exist_ok=True)
        for stem, rows in named.items():
            with (args.csv / f"{args.name}-{stem}.csv").open("w", newline="") as f:
                csv.writer(f, lineterminator="\n").writerows(rows)
    if args.old is not None:
        old = {}
        for stem in named:
            path = args.old.parent / f"{args.old.name}{stem}.csv"
            if path.is_file():
                with path.open(newline="") as f:
                    old[stem] = list(csv.reader(f))
            else:
                print(f"note: no earlier table {path} for {stem}: its verdicts are not compared")
        changes = verdict_changes(old, named)
        print(f"\nverdicts against {args.old}*.csv:\n")
        print(plain_markdown(changes))
        if args.csv is not None:
            _changes_csv(changes, args.csv / "verdict-changes.csv")
    return text


def _changes_csv(changes: pd.DataFrame, path: Path) -> None:
    """The changes as docs/comparison.md shows them (docs/data/comparison/verdict-changes.csv)."""
    rows = [["scene", "side", "earlier: best", "earlier: top group", "now: best"]]
    rows[0] += ["now: top group", "changed"]
    for r in changes.itertuples():
        rows.append(
            [r.table, r.side, r.old_best, r.old_top, r.new_best, r.new_top, r.changed or "–"]
        )
    with path.open("w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)


def _stem(name: str) -> str:
    """A table's file stem from its problem or group: ``arm = panda`` → ``arm-panda``."""
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


if __name__ == "__main__":
    main()
