"""``bench report``: indicators and statistics computed from the stored fronts (docs/spec.md §8).

Per problem configuration of an experiment:

* reference set: the problem's analytic Pareto front when its registry entry says it has one
  (ZDT/DTLZ), otherwise the non-dominated union of every run's feasible front in the
  experiment; which one is recorded;
* normalisation by the reference set's ideal and nadir points;
* every indicator of the table in :mod:`benchmark.indicators` per run (an empty front gets
  the indicator's declared value: hv = 0, igd_plus = inf, gspread undefined);
* statistics (:mod:`benchmark.analysis.statistics`): undefined values count as the worst.
"""

from __future__ import annotations

import collections
import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from moocore import is_nondominated

import problems

from .. import atomic, indicators, plugins
from ..store import RunConfig, StoredRun, StoreError, as_tuples
from .statistics import COLUMNS, summary_table


@dataclass(frozen=True)
class ReferenceSet:
    problem: str
    kind: str  # "analytic" or "union"
    points: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray


def problem_label(run: StoredRun) -> str:
    """Problem name plus the resolved settings that differ from its defaults."""
    return run.config.problem.label


def algorithm_label(run: StoredRun) -> str:
    """Algorithm name plus the resolved options (but pop_size) that differ from its defaults."""
    return run.config.algorithm.label


def _analytic_front(run: StoredRun) -> np.ndarray | None:
    cfg = run.config.problem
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


def reference_set(label: str, runs: list[StoredRun]) -> ReferenceSet:
    front = _analytic_front(runs[0])
    kind = "analytic"
    if front is None:
        kind = "union"
        parts = [r.objectives() for r in runs if len(r.front)]
        if not parts:
            m = len([c for c in runs[0].front.columns if c.startswith("f")])
            return ReferenceSet(label, kind, np.empty((0, m)), np.zeros(m), np.ones(m))
        allf = np.unique(np.vstack(parts), axis=0)
        front = allf[is_nondominated(allf)]
    return ReferenceSet(label, kind, front, front.min(axis=0), front.max(axis=0))


def run_indicators(f: np.ndarray, ref: ReferenceSet) -> dict[str, float]:
    """Every registered indicator of the front ``f`` (n, m) against ``ref``."""
    fn = indicators.normalize(f, ref.ideal, ref.nadir) if len(f) else f
    rn = indicators.normalize(ref.points, ref.ideal, ref.nadir)
    values = {}
    for name in indicators.names():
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


def tidy_table(
    runs: list[StoredRun], failed: Sequence[RunConfig] = ()
) -> tuple[pd.DataFrame, dict[str, ReferenceSet]]:
    """Columns problem, algorithm, seed, indicator, value (one row per run and indicator).

    A run that raised (``failed``) has no front: its values are NaN, which every statistic
    counts as the worst value."""
    groups: dict[str, list[StoredRun]] = {}
    for run in runs:
        groups.setdefault(problem_label(run), []).append(run)
    rows = []
    refs = {}
    for label, members in sorted(groups.items()):
        ref = reference_set(label, members)
        refs[label] = ref
        for run in members:
            values = run_indicators(run.objectives(), ref)
            alg = algorithm_label(run)
            seed = run.config.seed_index
            rows += [(label, alg, seed, name, value) for name, value in values.items()]
    for cfg in failed:
        label, alg, seed = cfg.problem.label, cfg.algorithm.label, cfg.seed_index
        rows += [(label, alg, seed, name, math.nan) for name in indicators.names()]
    table = pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])
    table = table.sort_values(
        ["problem", "algorithm", "seed", "indicator"], kind="stable"
    ).reset_index(drop=True)
    return table, refs


#: the summary's columns: the statistics' plus the number of runs that raised
SUMMARY_COLUMNS = [
    *COLUMNS[: COLUMNS.index("n_undefined") + 1],
    "n_failed",
    *COLUMNS[COLUMNS.index("n_undefined") + 1 :],
]


def summarise(tidy: pd.DataFrame, failed: Sequence[RunConfig] = ()) -> pd.DataFrame:
    """The summary of a tidy table with the registered indicators' directions; ``n_failed``
    counts the runs that raised (they are also among ``n_undefined``)."""
    direction = {n: indicators.describe(n).higher_is_better for n in indicators.names()}
    summary = summary_table(tidy, direction)
    counts = collections.Counter((c.problem.label, c.algorithm.label) for c in failed)
    summary["n_failed"] = [
        counts.get(k, 0) for k in zip(summary.problem, summary.algorithm, strict=True)
    ]
    return summary[SUMMARY_COLUMNS]


def current_keys(root: Path) -> list[str] | None:
    """Keys of the cells of the last ``bench run`` on this experiment (from experiment.json),
    or ``None`` if unknown (then every stored run is reported)."""
    path = root / "experiment.json"
    try:
        text = path.read_text()
    except OSError:
        return None
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    if not isinstance(data, dict):  # damaged: reading every stored run could mix budgets
        raise StoreError(
            f"{str(path)!r} is damaged, so which runs belong to the experiment is unknown; "
            "run its `bench run` command again (stored runs are kept) to rewrite it"
        )
    cells = data.get("cells")
    return list(cells) if isinstance(cells, list) else None


def write_report(
    root: Path,
    tidy: pd.DataFrame,
    summary: pd.DataFrame,
    refs: dict[str, ReferenceSet],
    skipped_damaged: Sequence[str] = (),
) -> Path:
    """Write indicators.csv, summary.csv, reference_<i>.csv and reference.json under root/report.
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
            "kind": ref.kind,
            "points": len(ref.points),
            "file": name,
            "ideal": ref.ideal.tolist(),
            "nadir": ref.nadir.tolist(),
            "hv_reference_point": indicators.REF_POINT,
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


def summary_indicators(summary: pd.DataFrame) -> list[tuple[str, bool]]:
    """The indicators present in ``summary``, in the registry's order, each with whether
    higher is better."""
    present = set(summary.indicator)
    return [
        (n, indicators.describe(n).higher_is_better) for n in indicators.names() if n in present
    ]


def ranking_tables(summary: pd.DataFrame, alpha: float = 0.05) -> str:
    """Per indicator, the optimisers ranked across the problems (:mod:`.ranking`) in Markdown,
    with Friedman's test and the critical difference; ``ValueError`` when the experiment has
    fewer than 2 problems or 3 optimisers, or an optimiser missed a problem."""
    from .ranking import rank_across_problems

    parts = []
    for name, higher in summary_indicators(summary):
        table = rank_across_problems(summary, name, higher, alpha).table()
        a = table.attrs
        parts.append(
            f"**{name}** over {a['n_problems']} problems: Friedman χ² = "
            f"{a['friedman_statistic']:.4g}, p = {a['friedman_p']:.2g}; Nemenyi critical "
            f"difference {a['critical_difference']:.3g} at α = {alpha:g}\n\n"
            + plain_markdown(table)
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
