"""What an experiment's results write: the report's tables, the suite-level tables, the
figures and the HTML page, all under the experiment folder (``report/``, ``plots/``).

:class:`~benchmark.results.Results` returns tables; this module turns them into files, and
``bench report``, ``bench plot`` and the Python API compose its functions::

    from benchmark import open_results, reporting

    results = open_results(None, "cmp")
    reporting.write_report(results)        # report/: summary, tidy table, LaTeX
    reporting.save_plots(results)          # plots/: every figure of the figure table
    reporting.write_page(results)          # report/report.html
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from . import atomic, indicators
from .analysis import aggregates
from .analysis.picks import DEFAULT_PICKS
from .analysis.report import ReferenceSet
from .analysis.statistics import ALPHA
from .analysis.targets import TARGETS

if TYPE_CHECKING:
    from .results import Results

__all__ = [
    "auc_by_groups",
    "save_plots",
    "save_suite_plots",
    "write_page",
    "write_report",
    "write_report_files",
    "write_suite_tables",
]


def write_report(results: Results) -> Path:
    """Write the tables of ``bench report`` under ``directory/report`` and return it."""
    return write_report_files(
        results.directory,
        results.tidy(),
        results.summary(),
        results.reference_sets(),
        skipped_damaged=[c.key for c in results.damaged],
    )


def write_page(results: Results) -> Path:
    """Write the self-contained HTML page (``report/report.html``) and return its path."""
    from .page import write_page as write

    return write(results)


def auc_by_groups(
    results: Results, *, n_boot: int = aggregates.N_BOOT, seed: int = aggregates.BOOT_SEED
) -> pd.DataFrame:
    """``results.auc()`` for the whole experiment (``group`` = ``all``) and for every value
    of each column worth splitting by (``group`` = ``name = value``), stacked."""
    parts = [results.auc(n_boot=n_boot, seed=seed).assign(group="all")]
    for column in aggregates.group_columns(results.problem_groups()):
        table = results.auc(column, n_boot=n_boot, seed=seed)
        labels = [f"{column} = {v or '(none)'}" for v in table[column]]
        parts.append(table.assign(group=labels).drop(columns=column))
    table = pd.concat(parts, ignore_index=True)
    return table[["group", *[c for c in table.columns if c != "group"]]]


def write_suite_tables(results: Results) -> list[Path]:
    """Write the suite-level tables of ``bench report --suite-tables`` under
    ``directory/report/suite``: ``auc``, ``ert``, ``fixed_budget``, ``feasibility`` and
    (when the experiment can be ranked) ``ranking`` (of hv), each as CSV (every value;
    ``ert`` and ``fixed_budget`` name each problem's ``reference`` normalisation), Markdown
    and LaTeX (booktabs, escaped; the captions name the normalisations); return the paths
    (:mod:`benchmark.analysis.suite_tables`)."""
    from .analysis import suite_tables as st

    # every gap is relative to a reference set: the tables name the normalisation
    names = {k: str(getattr(r, "name", r.kind)) for k, r in results.reference_sets().items()}
    used = ", ".join(sorted(set(names.values())))
    auc = auc_by_groups(results)
    ert = results.ert().assign(reference=lambda t: t.problem.map(names))
    fixed = results.fixed_budget().assign(reference=lambda t: t.problem.map(names))
    budgets = aggregates.default_budgets(results.budget())
    feasible = aggregates.feasibility_at(results.first_feasible(), budgets)
    n = len(TARGETS)
    tables = [
        ("auc", auc, st.auc_display(auc),
         f"Area under the runtime ECDF ({n} hypervolume-gap targets, log evaluations 1 to "
         f"the budget) with its {auc.confidence.iloc[0]:.0%} bootstrap interval over "
         f"instances ({auc.n_boot.iloc[0]} draws, seed {auc.seed.iloc[0]}); reference "
         f"sets: {used}"),
        ("ert", ert, st.ert_display(ert),
         "ERT (expected evaluations with simulated restarts) to each hypervolume-gap "
         f"target, with successful/all runs; reference sets: {used}"),
        ("fixed_budget", fixed, st.fixed_budget_display(fixed),
         f"Hypervolume gap after e evaluations: median (IQR) over seeds; reference sets: {used}"),
        ("feasibility", feasible, st.feasibility_display(feasible),
         "Fraction of runs with a feasible point within e evaluations"),
    ]  # fmt: skip
    try:
        ranking = results.ranking()
    except ValueError:  # fewer problems or optimisers than a ranking needs: no table
        ranking = None
    if ranking is not None:
        a = ranking.attrs
        shown = ranking.assign(mean_rank=[f"{v:.2f}" for v in ranking.mean_rank])
        caption = (
            f"Mean rank by median hv over {a['n_problems']} problems (Friedman p = "
            f"{a['friedman_p']:.2g}; not separated: by {a['pairwise_test']} at "
            f"α = {a['alpha']:g})"
        )
        tables.append(("ranking", ranking, shown, caption))
    return st.write_tables(results.directory / "report" / "suite", tables)


def save_suite_plots(
    results: Results, figures: Sequence[str] | None = None, not_drawn: list[str] | None = None
) -> list[Path]:
    """Save the experiment-level figures under ``directory/plots`` and return the paths:
    ``ecdf_evaluations``, ``ecdf_seconds`` (when any run recorded seconds),
    ``ecdf_<group>`` per group column, ``feasibility`` and ``cd_hv`` (the
    critical-difference diagram, when the experiment can be ranked). ``figures`` keeps those
    whose stem starts with one of the names; a figure so asked for that the data cannot give
    is appended to ``not_drawn`` as ``"stem: why"``."""
    from .figures import output
    from .figures.ecdf import ecdf_figure, feasibility_figure
    from .figures.ranking import cd_figure

    wanted = None if figures is None else tuple(figures)

    def keep(stem: str) -> bool:
        return wanted is None or stem.startswith(wanted)

    # (stem, drawing function, its arguments): drawn and saved in worker processes when
    # there are several, since each is independent of the others
    specs: list[output.FigureSpec] = []
    runtimes = results.runtimes()
    budget, start = results.budget(), aggregates.first_generation(runtimes)
    asked = [] if not_drawn is None or wanted is None else not_drawn
    if keep("ecdf_evaluations"):
        options: dict[str, object] = {"budget": budget, "start": start}
        specs.append(("ecdf_evaluations", ecdf_figure, (results.ecdf(),), options))
    if keep("ecdf_seconds"):
        if np.isfinite(runtimes["seconds"]).any():
            table = results.ecdf(axis="seconds")
            specs.append(("ecdf_seconds", ecdf_figure, (table,), {"axis": "seconds"}))
        else:
            asked.append("ecdf_seconds: no run recorded its seconds")
    for column in aggregates.group_columns(results.problem_groups()):
        if keep(f"ecdf_{column}"):
            by_group: dict[str, object] = {"by": column, "budget": budget, "start": start}
            specs.append((f"ecdf_{column}", ecdf_figure, (results.ecdf(column),), by_group))
    if keep("feasibility"):
        table = results.feasibility()
        specs.append(("feasibility", feasibility_figure, (table,), {"budget": budget}))
    if keep("cd_hv"):
        try:
            specs.append(("cd_hv", cd_figure, (results.ranked("hv", ALPHA),), {}))
        except ValueError as exc:  # fewer problems or optimisers than a ranking needs
            asked.append(f"cd_hv: {exc}")
    return output.save_figures(specs, results.directory / "plots")


def save_plots(
    results: Results,
    runs: str = "best",
    picks: Sequence[str] = DEFAULT_PICKS,
    *,
    figures: Sequence[str] | None = None,
) -> list[Path]:
    """Save every figure of the figure table (:mod:`benchmark.figures`) that applies to
    each problem, as PNG and PDF under ``directory/plots`` — what ``bench plot`` writes —
    and return the paths. Built in: per problem the fronts (``runs``: each algorithm's
    best-median run or all), anytime and minimum-objective curves, box plots, the
    attainment surfaces and EAF differences (every pair; with more than four algorithms
    the best by median hypervolume against its three runners-up) and, for problems
    tagged ``robot``, the trajectory and arm figures of each of the ``picks`` of every
    algorithm's best-median run. ``figures`` draws only the figures of those names. A
    figure with nothing to draw (e.g. no feasible point for an attainment function) is
    left out. The experiment-level figures ``bench plot`` adds (runtime ECDFs,
    feasibility, CD diagram) are :func:`save_suite_plots`'."""
    from .figures import output, table

    options = table.PlotOptions(runs=runs, picks=tuple(picks))
    folder = results.directory / "plots"
    paths: list[Path] = []
    for item in table.draw_all(results, options, only=figures):
        if item.figure is not None:
            paths += output.save_figure(item.figure, folder, item.stem)
    return paths


def write_report_files(
    root: Path,
    tidy: pd.DataFrame,
    summary: pd.DataFrame,
    refs: dict[str, ReferenceSet],
    skipped_damaged: Sequence[str] = (),
) -> Path:
    """Write indicators.csv, summary.csv, reference_<i>.csv and reference.json under root/report
    (per problem: the normalisation's name, kind, source, the points' SHA-256 and normalised
    hypervolume, ideal, nadir).
    ``skipped_damaged``: keys of damaged runs left out (recorded in reference.json, whose union
    reference sets were computed without them)."""
    out = root / "report"
    out.mkdir(parents=True, exist_ok=True)
    _atomic_csv(tidy, out / "indicators.csv")
    _atomic_csv(summary, out / "summary.csv")
    meta: dict[str, Any] = {}
    for i, (label, ref) in enumerate(sorted(refs.items())):
        name = f"reference_{i}.csv"
        _atomic_csv(
            pd.DataFrame(ref.points, columns=[f"f{j}" for j in range(ref.points.shape[1])]),
            out / name,
        )
        meta[label] = {
            "reference": ref.name,
            "kind": ref.kind,
            "source": ref.source,
            "sha256": ref.sha256,
            "hv": ref.hv,
            "points": len(ref.points),
            "file": name,
            "ideal": ref.ideal.tolist(),
            "nadir": ref.nadir.tolist(),
            "hv_reference_point": indicators.REF_POINT,
            "normalisation": indicators.NORMALISATION,
        }
    if skipped_damaged:
        meta["skipped_damaged_runs"] = {
            "keys": list(skipped_damaged),
            "note": "damaged runs left out of every table and of the union reference sets",
        }
    atomic.write_text(out / "reference.json", json.dumps(meta, indent=2))
    return out


def _atomic_csv(frame: pd.DataFrame, path: Path) -> None:
    atomic.write_text(path, frame.to_csv(index=False))


def closing_lines(results: Results, command_name: str, most: int = 4) -> list[str]:
    """What ``bench run`` says after its last cell: the median hypervolume of each algorithm
    per problem (with more than ``most`` problems: the median over the problems of those
    medians, and on how many problems each is best), the runs that failed, and the command
    to type next (``command_name``: the experiment's ``--name``, with ``--out`` when needed)."""
    from .analysis.report import indicator_summary

    failed = len(results.failed)
    tail = [
        f"failed: {failed} run(s), each recorded with its traceback (bench report lists them; "
        "the next bench run retries them)"
        if failed
        else "failed: none",
        f"next: bench report {command_name} --html",
    ]
    if not results.keys:
        return ["hv: no finished run", *tail]
    hv = indicator_summary(results.runs, results.failed, refs=results.reference_sets())
    medians = hv.pivot_table(index="problem", columns="algorithm", values="median", dropna=False)

    def value(v: float) -> str:  # a median of failed runs (the worst value) is no number
        return f"{v:.3f}" if np.isfinite(v) else "–"

    if len(medians) <= most:
        parts = [
            f"{problem}: "
            + ", ".join(f"{a} {value(v)}" for a, v in row.dropna().sort_values()[::-1].items())
            for problem, row in medians.iterrows()
        ]
        head = "hv (median over seeds): " + " | ".join(parts)
    else:
        overall = medians.median().sort_values()[::-1]
        wins = medians.idxmax(axis=1).value_counts()
        head = (
            f"hv over {len(medians)} problems (median of the per-problem medians; best on): "
            + ", ".join(f"{a} {v:.3f} ({int(wins.get(a, 0))})" for a, v in overall.items())
        )
    return [head, *tail]
