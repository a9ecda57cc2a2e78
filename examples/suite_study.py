"""The suite study's tables (docs/suite.md) from a stored experiment.

    bench run --config examples/suite_study.toml --jobs 2     # the runs (results/suite-study)
    python examples/suite_study.py [--out DIR] [--name suite-study] [--alpha 0.05]

Prints, in Markdown, per arm, family and tier: the optimisers most often best by median
hypervolume, how often each is in the top group the tests cannot separate, and on how many
instances the README's single-scene verdict (the generational MOEAs lead and beat every PSO)
holds (by medians; significantly); then the same per instance, with the `paper` control first.
"""

from __future__ import annotations

import argparse

import problems
from benchmark import open_results
from benchmark.analysis.report import plain_markdown
from benchmark.studies.suite_study import family_table, instance_verdicts


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=None, help="results folder (default: the project's)")
    parser.add_argument("--name", default="suite-study")
    parser.add_argument("--alpha", type=float, default=0.05)
    args = parser.parse_args(argv)
    verdicts = instance_verdicts(open_results(args.out, args.name).summary(), alpha=args.alpha)
    order = {m.label: i for i, m in enumerate(problems.suite_members("trajectory-v1"))}
    verdicts = verdicts.sort_values("instance", key=lambda s: s.map(order).fillna(-1))
    suite = verdicts[verdicts.arm != ""]
    print(plain_markdown(family_table(suite)))
    print(
        f"\nverdict holds by medians on {int(suite.medians.sum())} of {len(suite)} instances, "
        f"significantly (Holm p < {args.alpha}) on {int(suite.verdict.sum())}\n"
    )
    print(plain_markdown(verdicts))


if __name__ == "__main__":
    main()
