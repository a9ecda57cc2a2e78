"""``bench report``: indicators and statistics computed from the stored fronts (docs/spec.md §8).

Per problem configuration of an experiment:

* reference set (:func:`reference_set`, docs/references.md), the first that applies: the
  *fixed* reference of the run's problem identity (package data or an extra collection file,
  versioned and checksummed: :mod:`.references`), the problem's *analytic* Pareto front when
  its registry entry says it has one, else the *experiment union* (the non-dominated union of
  every run's feasible front in the experiment, which changes when runs are added);
  ``reference="union"`` asks for the union everywhere. Which one is named in the summary's
  ``reference`` column and in reference.json;
* normalisation by the reference set's ideal and nadir points;
* every indicator of the table in :mod:`benchmark.indicators` per run (an empty front gets
  the indicator's declared value: hv = 0, igd_plus = inf, gspread undefined);
* statistics (:mod:`benchmark.analysis.statistics`): undefined values count as the worst.
"""

from __future__ import annotations

import collections
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

import problems

from .. import indicators, plugins
from ..store import ComponentConfig, RunConfig, StoredRun, as_tuples
from .references import find, identity_key, nondominated_union, points_sha256, reference_hv
from .statistics import ALPHA, COLUMNS, summary_table

#: the normalisations ``reference=`` chooses from: the first reference that applies, or the
#: experiment union everywhere
REFERENCE_MODES = ("auto", "union")
#: the ``source`` of an experiment-union reference set
UNION_SOURCE = "experiment union"
#: the ``source`` of an analytic front computed by the problem
ANALYTIC_SOURCE = "problem.pareto_front()"


@dataclass(frozen=True)
class ReferenceSet:
    """The reference set indicators of one problem are computed against: ``points`` (r, m) in
    raw minimised objectives, normalised by ``ideal`` and ``nadir`` (m,). ``kind`` is
    ``"fixed"`` (a checksummed collection entry; ``source`` names the collection),
    ``"analytic"`` (the problem's own front) or ``"union"`` (the experiment's runs;
    ``source`` is ``"experiment union"``); ``sha256`` is the points'
    (:func:`.references.points_sha256`) and ``hv`` their normalised hypervolume
    (:data:`~benchmark.indicators.NORMALISATION`); both are computed when not given."""

    problem: str
    kind: str  # "fixed", "analytic" or "union"
    points: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray
    source: str = ""
    sha256: str = ""
    hv: float = math.nan

    def __post_init__(self) -> None:
        if not self.sha256:
            object.__setattr__(self, "sha256", points_sha256(self.points))
        if math.isnan(self.hv):
            hv = reference_hv(self.points, self.ideal, self.nadir)
            object.__setattr__(self, "hv", hv)

    @property
    def name(self) -> str:
        """The normalisation as every table names it: ``"fixed: <collection>"``,
        ``"analytic"`` or ``"experiment union"``."""
        if self.kind == "fixed":
            return f"fixed: {self.source}"
        return UNION_SOURCE if self.kind == "union" else self.kind


def problem_label(run: StoredRun) -> str:
    """Problem name plus the resolved settings that differ from its defaults."""
    return run.config.problem.label


def algorithm_label(run: StoredRun) -> str:
    """Algorithm name plus the resolved options (but pop_size) that differ from its defaults."""
    return run.config.algorithm.label


def analytic_front(cfg: ComponentConfig) -> np.ndarray | None:
    """The analytic Pareto front (r, m) of a run's problem when its registry entry says it has
    one (``problem.pareto_front()``), else None."""
    facts = cfg.facts or {}  # records before facts were stored: ask the registry
    analytic = facts.get("analytic_front")
    if analytic is None:
        analytic = plugins.resolve("problems", cfg.name).analytic_front
    if not analytic:
        return None
    plugins.resolve("problems", cfg.name)  # computing the front needs the problem's code
    problem = problems.get_problem(cfg.name, **as_tuples(dict(cfg.options)))
    front = problem.pareto_front()
    return None if front is None else np.atleast_2d(np.asarray(front, dtype=float))


def reference_set(
    label: str,
    runs: list[StoredRun],
    *,
    reference: str = "auto",
    references: Sequence[Path | str] = (),
) -> ReferenceSet:
    """The reference set of the runs of problem ``label``: with ``reference="auto"`` the
    fixed reference of their problem identity (searched in the extra collection files
    ``references``, then those of ``$TRAJBENCH_REFERENCES``, then the package's; only when
    every run has the same identity), else the analytic front, else the experiment union;
    ``reference="union"`` the experiment union always."""
    check_reference_mode(reference)
    if reference == "auto":
        fixed = _fixed_reference(label, runs, references)
        if fixed is not None:
            return fixed
        front = analytic_front(runs[0].config.problem)
        if front is not None:
            return ReferenceSet(
                label, "analytic", front, front.min(axis=0), front.max(axis=0), ANALYTIC_SOURCE
            )
    parts = [r.objectives() for r in runs if len(r.front)]
    if not parts:
        m = len([c for c in runs[0].front.columns if c.startswith("f")])
        return ReferenceSet(label, "union", np.empty((0, m)), np.zeros(m), np.ones(m), UNION_SOURCE)
    front = nondominated_union(parts)
    return ReferenceSet(label, "union", front, front.min(axis=0), front.max(axis=0), UNION_SOURCE)


def check_reference_mode(reference: str) -> None:
    if reference not in REFERENCE_MODES:
        raise ValueError(
            f"reference={reference!r}; use 'auto' (fixed, else analytic, else the experiment "
            "union) or 'union' (the experiment union everywhere)"
        )


def _fixed_reference(
    label: str, runs: list[StoredRun], extra: Sequence[Path | str]
) -> ReferenceSet | None:
    keys = {identity_key(r.config.problem) for r in runs}
    if len(keys) != 1:  # one label, several configurations (e.g. all stored runs): none fits all
        return None
    found = find(runs[0].config.problem, extra)
    if found is None:
        return None
    return ReferenceSet(
        label,
        "fixed",
        found.points,
        found.ideal,
        found.nadir,
        source=found.collection,
        sha256=found.sha256,
    )  # its hv is computed under the current normalisation, not read from the file


def run_indicators(
    f: np.ndarray, ref: ReferenceSet, names: Sequence[str] | None = None
) -> dict[str, float]:
    """Every registered indicator (or those of ``names``) of the front ``f`` (n, m) against
    ``ref``."""
    fn = indicators.normalize(f, ref.ideal, ref.nadir) if len(f) else f
    rn = indicators.normalize(ref.points, ref.ideal, ref.nadir)
    values = {}
    for name in indicators.names() if names is None else names:
        entry = indicators.describe(name)
        try:
            values[name] = entry.compute(fn, rn)
        except Exception as exc:  # a plug-in indicator must not take the report down
            values[name] = math.nan
            _warn_once(
                name,
                f"indicator {name!r} ({entry.origin}) raised {type(exc).__name__}: {exc}; its "
                "values are NaN, the worst value in every statistic",
            )
    return values


_warned: set[str] = set()


def _warn_once(key: str, message: str) -> None:
    if key not in _warned:
        _warned.add(key)
        warnings.warn(message, RuntimeWarning, stacklevel=3)


def _by_problem(runs: Sequence[StoredRun]) -> dict[str, list[StoredRun]]:
    groups: dict[str, list[StoredRun]] = {}
    for run in runs:
        groups.setdefault(problem_label(run), []).append(run)
    return dict(sorted(groups.items()))


def reference_sets(
    runs: Sequence[StoredRun], *, reference: str = "auto", references: Sequence[Path | str] = ()
) -> dict[str, ReferenceSet]:
    """Per problem label of ``runs``, its :func:`reference_set` (a fixed or analytic one
    reads no run's front; only the experiment union does)."""
    check_reference_mode(reference)
    return {
        label: reference_set(label, members, reference=reference, references=references)
        for label, members in _by_problem(runs).items()
    }


def tidy_table(
    runs: list[StoredRun],
    failed: Sequence[RunConfig] = (),
    *,
    reference: str = "auto",
    references: Sequence[Path | str] = (),
    refs: dict[str, ReferenceSet] | None = None,
    names: Sequence[str] | None = None,
) -> tuple[pd.DataFrame, dict[str, ReferenceSet]]:
    """Columns problem, algorithm, seed, indicator, value (one row per run and indicator),
    against the reference sets of :func:`reference_set` (``reference``, ``references``; or
    ``refs``, those of :func:`reference_sets` already made); ``names``: only these
    indicators (default every registered one); ``attrs["reference"]`` names each problem's
    normalisation (:attr:`ReferenceSet.name`).

    A run that raised (``failed``) has no front: its values are NaN, which every statistic
    counts as the worst value."""
    check_reference_mode(reference)
    plugins.load_entry_points()  # the installed plug-in indicators are columns too
    if refs is None:
        refs = reference_sets(runs, reference=reference, references=references)
    chosen = list(indicators.names()) if names is None else list(names)
    rows = []
    for label, members in _by_problem(runs).items():
        ref = refs[label]
        for run in members:
            values = run_indicators(run.objectives(), ref, chosen)
            alg = algorithm_label(run)
            seed = run.config.seed_index
            rows += [(label, alg, seed, name, value) for name, value in values.items()]
    for cfg in failed:
        label, alg, seed = cfg.problem.label, cfg.algorithm.label, cfg.seed_index
        rows += [(label, alg, seed, name, math.nan) for name in chosen]
    table = pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])
    table = table.sort_values(
        ["problem", "algorithm", "seed", "indicator"], kind="stable"
    ).reset_index(drop=True)
    table.attrs["reference"] = {label: ref.name for label, ref in refs.items()}
    return table, refs


#: the summary's columns: the statistics' plus the number of runs that raised, and the
#: normalisation the problem's values are computed with (:attr:`ReferenceSet.name`)
SUMMARY_COLUMNS = [
    *COLUMNS[: COLUMNS.index("n_undefined") + 1],
    "n_failed",
    *COLUMNS[COLUMNS.index("n_undefined") + 1 :],
    "reference",
]


def summarise(
    tidy: pd.DataFrame,
    failed: Sequence[RunConfig] = (),
    refs: dict[str, ReferenceSet] | None = None,
) -> pd.DataFrame:
    """The summary of a tidy table with the registered indicators' directions; ``n_failed``
    counts the runs that raised (they are also among ``n_undefined``); ``reference`` names
    each problem's normalisation, from ``refs`` or else the tidy table's
    ``attrs["reference"]`` (``""`` when neither says)."""
    direction = {n: indicators.describe(n).higher_is_better for n in indicators.names()}
    summary = summary_table(tidy, direction)
    counts = collections.Counter((c.problem.label, c.algorithm.label) for c in failed)
    summary["n_failed"] = [
        counts.get(k, 0) for k in zip(summary.problem, summary.algorithm, strict=True)
    ]
    names = (
        {label: ref.name for label, ref in refs.items()}
        if refs is not None
        else dict(tidy.attrs.get("reference", {}))
    )
    summary["reference"] = [str(names.get(label, "")) for label in summary.problem]
    return summary[SUMMARY_COLUMNS]


def indicator_summary(
    runs: list[StoredRun],
    failed: Sequence[RunConfig] = (),
    names: Sequence[str] = ("hv",),
    *,
    references: Sequence[Path | str] = (),
    refs: dict[str, ReferenceSet] | None = None,
) -> pd.DataFrame:
    """The :func:`summarise` rows of the indicators ``names`` only (default the hypervolume),
    against :func:`tidy_table`'s reference sets (``references``, or ``refs`` already made):
    for readings that need no other indicator, which cost more (IGD+ against a large
    reference set most)."""
    tidy, made = tidy_table(runs, failed, references=references, refs=refs, names=names)
    return summarise(tidy, failed, made)


def summary_indicators(summary: pd.DataFrame) -> list[tuple[str, bool]]:
    """The indicators present in ``summary``, in the registry's order, each with whether
    higher is better."""
    present = set(summary.indicator)
    return [
        (n, indicators.describe(n).higher_is_better) for n in indicators.names() if n in present
    ]


def ranking_tables(summary: pd.DataFrame, alpha: float = ALPHA) -> str:
    """Per indicator, the optimisers ranked across the problems (:mod:`.ranking`) in Markdown,
    with Friedman's test and the pairwise tests' name; ``ValueError`` when the experiment has
    fewer than 2 problems or 3 optimisers, or an optimiser missed a problem."""
    from .ranking import rank_across_problems

    parts = []
    for name, higher in summary_indicators(summary):
        table = rank_across_problems(summary, name, higher, alpha).table()
        a = table.attrs
        parts.append(
            f"**{name}** over {a['n_problems']} problems: Friedman χ² = "
            f"{a['friedman_statistic']:.4g}, p = {a['friedman_p']:.2g}; not separated: by "
            f"{a['pairwise_test']} at α = {alpha:g}\n\n" + plain_markdown(table)
        )
    return "\n\n".join(parts)


def render(summary: pd.DataFrame, fmt: str) -> str:
    """The summary in ``table`` (plain text), ``markdown`` or ``latex`` form (every text
    escaped, so it compiles), the comparison tables of a paper (``paper-latex``,
    ``paper-markdown``: :mod:`benchmark.analysis.tables`) or the rankings across problems
    (``ranking``: :func:`ranking_tables`)."""
    if fmt.startswith("paper-"):
        from .tables import paper_tables

        return paper_tables(summary, fmt.removeprefix("paper-"), summary_indicators(summary))
    if fmt == "ranking":
        return ranking_tables(summary)
    view = summary.copy()
    view = view[[c for c in SUMMARY_COLUMNS if c != "best"]]
    if fmt == "markdown":
        return (
            view.to_markdown(index=False, floatfmt=".4g")
            if _has_tabulate()
            else plain_markdown(view)
        )
    if fmt == "latex":
        return view.to_latex(index=False, float_format="%.4g", escape=True)
    with pd.option_context(
        "display.width", 200, "display.max_rows", 10_000, "display.max_columns", 20
    ):
        return view.to_string(index=False, float_format=lambda v: f"{v:.4g}")


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


def plain_markdown(view: pd.DataFrame) -> str:
    """``view`` as a Markdown table without the optional tabulate package (floats to 4
    significant digits)."""
    head = "| " + " | ".join(view.columns) + " |"
    sep = "|" + "---|" * len(view.columns)
    body = [
        "| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row) + " |"
        for row in view.itertuples(index=False)
    ]
    return "\n".join([head, sep, *body])
