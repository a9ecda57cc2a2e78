"""The comparison tables of docs/comparison.md from a stored experiment.

    bench run --config examples/comparison.toml --jobs 2      # the runs (results/comparison)
    python examples/comparison.py [--out DIR] [--name comparison] [--pace-setter nsga2]

Prints, per problem, every optimiser's hypervolume at equal evaluations (the report's summary:
median (IQR), Holm-corrected Mann–Whitney p against the best) beside its hypervolume at equal
wall time (read from each run's batch log at the pace-setter's median whole-run seconds), the
evaluations it had done by then and its own seconds per run.
"""

from __future__ import annotations

import argparse

from benchmark import open_results
from benchmark.studies.comparison import PACE_SETTER, comparison_markdown, comparison_table


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="results folder (default: the project's)")
    parser.add_argument("--name", default="comparison")
    parser.add_argument("--pace-setter", default=PACE_SETTER)
    args = parser.parse_args(argv)
    results = open_results(args.out, args.name)
    table = comparison_table(results, pace_setter=args.pace_setter)
    text = comparison_markdown(table)
    print(text)
    refs = sorted({f"{p}: {r.name}" for p, r in results.reference_sets().items()})
    print(f"reference sets: {', '.join(refs)}")
    return text


if __name__ == "__main__":
    main()
