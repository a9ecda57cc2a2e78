"""The suite study's tables (docs/suite.md) from a stored experiment.

    bench run --config examples/suite_study.toml --jobs 2     # the runs (results/suite-study)
    python examples/suite_study.py [--out DIR] [--name suite-study] [--alpha 0.05] \
        [--figures DIR]

Prints, in Markdown, per arm, family and tier: the optimisers most often best by median
hypervolume, how often each is in the top group the tests cannot separate, and on how many
instances the README's single-scene verdict (the generational MOEAs lead and beat every PSO)
holds (by medians; significantly); then the same per instance, with the `paper` control first;
then the aggregate verdict: the area under each optimiser's runtime ECDF per arm (with its
bootstrap interval) and the ranking across the problems. ``--figures DIR`` also writes the
runtime ECDF per arm and the critical-difference diagram there (PNG).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

import problems
from benchmark import open_results
from benchmark.analysis.report import plain_markdown
from benchmark.analysis.statistics import ALPHA
from benchmark.studies.suite_study import family_table, instance_verdicts


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="results folder (default: the project's)")
    parser.add_argument("--name", default="suite-study")
    parser.add_argument("--alpha", type=float, default=ALPHA)
    parser.add_argument("--figures", type=Path, default=None, help="write the figures here")
    parser.add_argument(
        "--csv", type=Path, default=None, help="also write each table as a CSV here (as printed)"
    )
    args = parser.parse_args(argv)
    results = open_results(args.out, args.name)
    verdicts = instance_verdicts(results.summary(), alpha=args.alpha)
    order = {m.label: i for i, m in enumerate(problems.suite_members("trajectory-v1"))}
    verdicts = verdicts.sort_values("instance", key=lambda s: s.map(order).fillna(-1))
    suite = verdicts[verdicts.arm != ""]
    print(plain_markdown(family_table(suite)))
    print(
        f"\nverdict holds by medians on {int(suite.medians.sum())} of {len(suite)} instances, "
        f"significantly (Holm p < {args.alpha}) on {int(suite.verdict.sum())}\n"
    )
    print(plain_markdown(verdicts))
    kinds = sorted({r.name for r in results.reference_sets().values()})
    print(f"\nreference sets: {', '.join(kinds)}")
    resolutions = sorted(set(results.runtimes().resolution))
    auc = results.auc("arm").sort_values(["arm", "auc"], ascending=[True, False])
    print(f"\narea under the runtime ECDF per arm (runtimes from: {', '.join(resolutions)}):\n")
    columns = ["arm", "algorithm", "auc", "low", "high", "instances"]
    print(plain_markdown(auc[columns]))
    ranking = results.ranking(alpha=args.alpha)
    a = ranking.attrs
    print(
        f"\nranking by median hv over {a['n_problems']} problems: Friedman p = "
        f"{a['friedman_p']:.2g}; not separated: by {a['pairwise_test']}\n"
    )
    print(plain_markdown(ranking))
    if args.csv is not None:
        args.csv.mkdir(parents=True, exist_ok=True)
        tables = {"families": family_table(suite), "instances": verdicts}
        tables |= {"auc": auc[columns], "ranking": ranking}
        for stem, table in tables.items():
            _printed(table).to_csv(args.csv / f"{args.name}-{stem}.csv", index=False)
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
        results.plot_ecdf("arm").savefig(args.figures / "suite_ecdf_arm.png", dpi=110)
        results.plot_cd().savefig(args.figures / "suite_cd_hv.png", dpi=110)


def _printed(table: pd.DataFrame) -> pd.DataFrame:
    """The cells as :func:`plain_markdown` prints them (floats to 4 significant digits)."""
    return table.map(lambda v: f"{v:.4g}" if isinstance(v, float) else str(v))


if __name__ == "__main__":
    main()
