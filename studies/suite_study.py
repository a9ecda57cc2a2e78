"""Does a single-scene verdict carry over to a family of scenes? The suite study of
``docs/suite.md``.

The README's verdict on the ``paper`` problem is that the generational MOEAs tie at the top
and beat every PSO. :func:`instance_verdicts` checks it on each instance of a suite from an
experiment's summary table (``Results.summary()``): the best optimiser by median hypervolume,
the optimisers the tests cannot separate from it, and whether the verdict holds there, read
two ways: *by medians* — the best is a generational MOEA and every generational MOEA of the study
has a better median than every PSO — and *significantly* — the best is a generational MOEA and every PSO is worse than the
best at the given significance level (Holm-corrected Mann–Whitney, the summary's ``p_holm``;
with few seeds this reading is limited by the tests' power, not by the optimisers).
:func:`family_table` counts the verdicts per arm, family and tier.

Run from a checkout's root (the command prints the tables):

The suite study's tables (docs/suite.md) from a stored experiment.

    bench run --config examples/suite_study.toml --jobs 2     # the runs (results/suite-study)
    python -m studies.suite_study [--out DIR] [--name suite-study] [--alpha 0.05] \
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
import re
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from benchmark import open_results
from benchmark.analysis.report import plain_markdown
from benchmark.analysis.statistics import ALPHA
from benchmark.figures import views

#: the optimisers of the study (docs/suite.md)
STUDY_ALGORITHMS = ("mopso", "mopso-hv", "nsga2", "moead", "smsemoa", "agemoea", "random")


def _of_family(name: str, family: str) -> bool:
    """Whether optimiser label ``name`` is registered with the family tag ``family``
    (``generational``: the "top" of the README's verdict; ``swarm``: what it says the MOEAs
    beat); a label that is no registered name (an option grid's) belongs to no family."""
    import algorithms

    try:
        return algorithms.family(name) == family
    except ValueError:
        return False


_INSTANCE = re.compile(r'instance="([^"]+)"')


def instance_of(label: str) -> str:
    """The instance id ``arm/family/tier/index`` in a problem label such as
    ``trajectory-v1[instance="paper/pole/hard/1"]``; the label itself if it names none."""
    match = _INSTANCE.search(label)
    return match.group(1) if match else label


def instance_verdicts(
    summary: pd.DataFrame, indicator: str = "hv", alpha: float = ALPHA
) -> pd.DataFrame:
    """One row per problem of ``summary`` (the columns of ``Results.summary()``): ``instance``,
    ``arm``, ``family``, ``tier`` (from an ``arm/family/tier/index`` id, else empty),
    ``best`` (the best median of ``indicator``), ``not_separated`` (the optimisers whose
    ``p_holm`` ≥ ``alpha`` against it, the best included, sorted: the test found no
    difference, which is not evidence of equivalence), ``medians`` (bool: the best is
    generational and the worst median of the generational MOEAs is better than the best median
    of the swarms) and ``verdict``
    (bool: the best is generational and every swarm of the study has ``p_holm`` < ``alpha``).
    Both are False when the study has no swarm or no generational MOEA."""
    if not 0 < alpha < 1:
        raise ValueError(f"alpha={alpha!r} is not allowed; it must be in (0, 1), e.g. {ALPHA}")
    from benchmark import indicators

    higher = indicators.describe(indicator).higher_is_better
    rows = []
    table = summary[summary.indicator == indicator]
    if table.empty:
        raise ValueError(
            f"the summary has no {indicator!r} rows; indicators present: "
            f"{', '.join(sorted(summary.indicator.unique())) or '(none)'}"
        )
    for problem, part in table.groupby("problem", sort=False):
        part = part.set_index("algorithm")
        best = str(part["best"].iloc[0])  # the summary names the best on every row
        p = part["p_holm"].fillna(1.0)  # the best has no test against itself
        top = sorted(a for a in part.index if a == best or p[a] >= alpha)
        swarms = [a for a in part.index if _of_family(a, "swarm")]
        generational = _of_family(best, "generational")
        verdict = generational and bool(swarms) and all(p[a] < alpha for a in swarms)
        moeas = [a for a in part.index if _of_family(a, "generational")]
        medians = (
            generational
            and bool(swarms)
            and _better(
                part.loc[moeas, "median"].min() if higher else part.loc[moeas, "median"].max(),
                part.loc[swarms, "median"].max() if higher else part.loc[swarms, "median"].min(),
                higher,
            )
        )
        instance = instance_of(str(problem))
        parts = instance.split("/")
        arm, family, tier = parts[:3] if len(parts) == 4 else ("", "", "")
        rows.append(
            {
                "instance": instance,
                "arm": arm,
                "family": family,
                "tier": tier,
                "best": best,
                "not_separated": ", ".join(top),
                "medians": medians,
                "verdict": verdict,
            }
        )
    return pd.DataFrame(rows)


def family_table(verdicts: pd.DataFrame) -> pd.DataFrame:
    """Per (arm, family, tier) of :func:`instance_verdicts`' rows: ``instances``, ``best``
    (the optimisers most often best, with their counts, e.g. ``nsga2 ×2, moead ×1``),
    ``top`` (how often each optimiser is in the top group the tests do not separate), ``medians`` and ``verdict``
    (``k/n`` instances where the README's verdict holds by medians, significantly)."""
    rows = []
    for (arm, family, tier), part in verdicts.groupby(["arm", "family", "tier"], sort=False):
        rows.append(
            {
                "arm": arm,
                "family": family,
                "tier": tier,
                "instances": len(part),
                "best": _counts(part["best"]),
                "top": _counts(a for group in part["not_separated"] for a in group.split(", ")),
                "medians": f"{int(part['medians'].sum())}/{len(part)}",
                "verdict": f"{int(part['verdict'].sum())}/{len(part)}",
            }
        )
    return pd.DataFrame(rows)


def _better(a: float, b: float, higher: bool) -> bool:
    return bool(a > b) if higher else bool(a < b)


def _counts(values: Iterable[str]) -> str:
    return ", ".join(f"{name} ×{n}" for name, n in Counter(values).most_common())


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
    order = _member_order(results.problem_groups().suite)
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
        views.ecdf(results, "arm").savefig(args.figures / "suite_ecdf_arm.png", dpi=110)
        views.cd(results).savefig(args.figures / "suite_cd_hv.png", dpi=110)


def _member_order(suites: Iterable[str]) -> dict[str, int]:
    """Each suite member's place in its suite (arm, family, tier, index), the suites in turn;
    a problem listed itself (the control) has none and comes first."""
    import problems
    from benchmark import plugins

    order: dict[str, int] = {}
    for suite in dict.fromkeys(s for s in suites if s):
        plugins.resolve("suites", suite)  # a suite file is registered on first use
        for member in problems.suite_members(suite):
            order.setdefault(member.label, len(order))
    return order


def _printed(table: pd.DataFrame) -> pd.DataFrame:
    """The cells as :func:`plain_markdown` prints them (floats to 4 significant digits)."""
    return table.map(lambda v: f"{v:.4g}" if isinstance(v, float) else str(v))


if __name__ == "__main__":
    main()
