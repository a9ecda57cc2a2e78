"""The tuning table of docs/gradient.md from the stored grid (examples/gradient_tuning.toml).

    bench run --config examples/gradient_tuning.toml --jobs 2
    python -m studies.gradient_tuning [--out DIR] [--csv FILE]

Prints, per setting (starts per round, IPOPT iterations per start), the median (IQR)
hypervolume over the tuning seeds and the mean Friedman rank over them; the best median
chooses the defaults of `ipopt-ms`. ``--csv`` also writes the table (docs/data/gradient/).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from benchmark import open_results


def main(argv: list[str] | None = None) -> list[list[str]]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="results folder (default: the project's)")
    parser.add_argument("--name", default="gradient-tuning")
    parser.add_argument("--csv", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    results = open_results(args.out, args.name)
    setting = {
        r.config.algorithm.label: (
            r.config.algorithm.resolved["pop_size"],
            r.config.algorithm.resolved["max_iter"],
        )
        for r in results.runs
    }
    summary = results.summary()
    hv = summary[summary.indicator == "hv"]
    hv = hv.assign(setting=hv.algorithm.map(setting)).sort_values("setting")
    rows = [["starts per round", "IPOPT iterations per start", "hv median (IQR)"]]
    rows[0].append("mean rank over the seeds")
    for row in hv.itertuples():
        starts, iterations = row.setting
        rows.append(
            [
                str(starts),
                str(iterations),
                f"{row.median:.3f} ({row.iqr:.3f})",
                f"{row.friedman_rank:.1f}",
            ]
        )
    for r in rows:
        print("| " + " | ".join(r) + " |")
    best = hv.loc[hv["median"].idxmax()]
    print(f"\nbest median: {best.setting} ({best['median']:.3f}); reference {best.reference}")
    if args.csv is not None:
        with args.csv.open("w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows(rows)
    return rows


if __name__ == "__main__":
    main()
