"""The comparison tables of docs/comparison.md from two stored experiments.

    bench run --config examples/comparison.toml --jobs 2        # equal evaluations
    bench run --config examples/comparison_time.toml --jobs 2   # equal time (a time budget)
    python examples/comparison.py [--out DIR] [--name comparison] [--timed comparison-time] \
        [--csv DIR]
    bench run --config examples/suite_comparison.toml --jobs 2
    bench run --config examples/suite_comparison_time.toml --jobs 2
    python examples/comparison.py --name suite-comparison --suite [--by arm]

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
from pathlib import Path

import pandas as pd

from benchmark import open_results
from benchmark.analysis.report import plain_markdown
from benchmark.studies.comparison import (
    comparison_cells,
    comparison_table,
    markdown,
    suite_comparison_cells,
    suite_comparison_table,
    verdict_changes,
)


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
