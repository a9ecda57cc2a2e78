"""The comparison tables of docs/comparison.md from a stored experiment.

    bench run --config examples/comparison.toml --jobs 2      # the runs (results/comparison)
    python examples/comparison.py [--out DIR] [--name comparison] [--pace-setter nsga2]
    bench run --config examples/suite_comparison.toml --jobs 2  # the suite's runs
    python examples/comparison.py --name suite-comparison --suite [--by arm]

Prints, per problem, every optimiser's hypervolume at equal evaluations (the report's summary:
median (IQR), Holm-corrected Mann–Whitney p against the best) beside its hypervolume at equal
wall time (read from each run's batch log at the pace-setter's median whole-run seconds), the
evaluations it had done by then and its own seconds per run. With ``--suite`` it reads the
runs across the instances instead, for all of them and per value of ``--by`` (a suite tag):
mean Friedman rank of the per-instance medians ("*": not separated from the first by the
pairwise Wilcoxon-Holm tests), instances won and the median over instances, at both equal evaluations and
equal time.
"""

from __future__ import annotations

import argparse

from benchmark import open_results
from benchmark.studies.comparison import (
    PACE_SETTER,
    comparison_markdown,
    comparison_table,
    suite_comparison_markdown,
    suite_comparison_table,
)


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="results folder (default: the project's)")
    parser.add_argument("--name", default="comparison")
    parser.add_argument("--pace-setter", default=PACE_SETTER)
    parser.add_argument("--suite", action="store_true", help="read across the instances")
    parser.add_argument("--by", default="arm", help="with --suite: the tag to group by")
    args = parser.parse_args(argv)
    results = open_results(args.out, args.name)
    if args.suite:
        table = suite_comparison_table(results, pace_setter=args.pace_setter, by=args.by)
        text = suite_comparison_markdown(table)
    else:
        text = comparison_markdown(comparison_table(results, pace_setter=args.pace_setter))
    print(text)
    sets = results.reference_sets().items()
    refs = sorted({r.name if args.suite else f"{p}: {r.name}" for p, r in sets})
    print(f"reference sets: {', '.join(refs)}")
    return text


if __name__ == "__main__":
    main()
