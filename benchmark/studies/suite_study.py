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
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable

import pandas as pd

from ..analysis.statistics import ALPHA

#: the optimisers of the study (docs/suite.md)
STUDY_ALGORITHMS = ("mopso", "mopso-hv", "nsga2", "moead", "smsemoa", "agemoea", "random")
#: generational MOEAs: the "top" of the README's verdict
GENERATIONAL = frozenset({"nsga2", "nsga3", "smsemoa", "spea2", "agemoea"})
#: particle swarms: what the verdict says the MOEAs beat
SWARMS = frozenset({"mopso", "mopso-hv", "mopso-paper", "mopso-cd", "cmopso"})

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
        swarms = [a for a in part.index if a in SWARMS]
        verdict = best in GENERATIONAL and bool(swarms) and all(p[a] < alpha for a in swarms)
        moeas = [a for a in part.index if a in GENERATIONAL]
        medians = (
            best in GENERATIONAL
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
