"""The leave-one-out sensitivity of the studies' verdicts to their reference sets
(docs/references.md): every algorithm of the reference union left out in turn.

    python examples/sensitivity.py --campaign reference-campaign-v2-robot \
        --campaign reference-campaign-v2-suite --study comparison --study suite-comparison \
        --study suite-study [--out DIR] [--csv FILE]

Prints, in Markdown, one row per study and left-out algorithm: on how many problems the best
optimiser or the top group changed, whether the leader across problems changed, how many
pairwise decisions flipped, and which. ``--csv`` also writes the table as printed (docs/data/comparison/sensitivity.csv).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from benchmark.analysis.report import plain_markdown
from benchmark.paths import results_dir
from benchmark.studies.sensitivity import leave_one_out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    parser.add_argument("--campaign", action="append", required=True, help="a reference campaign")
    parser.add_argument("--study", action="append", required=True, help="a study to re-judge")
    parser.add_argument("--csv", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else results_dir()
    with tempfile.TemporaryDirectory() as work:
        table = leave_one_out(
            {name: out / name for name in args.study},
            [out / name for name in args.campaign],
            Path(work),
            progress=lambda msg: print(f"  {msg}", flush=True),
        )
    printed = printed_table(table)
    print(plain_markdown(printed))
    if args.csv is not None:
        printed.to_csv(args.csv, index=False)


def printed_table(table: pd.DataFrame) -> pd.DataFrame:
    """The table as docs/comparison.md shows it (docs/data/comparison/sensitivity.csv)."""
    return pd.DataFrame(
        {
            "study": table.study,
            "reference without": table.left_out,
            "best changed": table.best_changed.astype(str),
            "top group changed": table.top_changed.astype(str),
            "leader changed": table.leader_changed.map({True: "yes", False: "no"}),
            "pairs flipped": table.pairs_flipped.astype(str),
            "what changed": table.changes.replace("", "–"),
        }
    )


if __name__ == "__main__":
    main()
