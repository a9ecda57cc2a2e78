"""The members that moved out of :class:`~benchmark.results.Results` in 0.2 (figures to
:mod:`benchmark.figures.views`, selections to :mod:`benchmark.analysis.selection`, writers to
:mod:`benchmark.reporting`, small helpers to :mod:`benchmark.analysis.aggregates`), each
forwarded for one release with a ``DeprecationWarning`` by ``Results.__getattr__``. Named by
module path, so the results layer does not depend on the views beside it; this module goes
with the deprecated names."""

from __future__ import annotations

import functools
import importlib
import warnings
from typing import Any

from .analysis import aggregates

# a ``Results`` is typed ``Any`` here: this module is imported by ``benchmark.results``, and
# naming the class would make the forwarding table a dependency cycle
Results = Any


#: deprecated ``Results`` members -> (module, function of a ``Results``) that replaces them
MOVED: dict[str, tuple[str, str]] = {
    **{
        f"plot_{view}": ("benchmark.figures.views", function)
        for view, function in {
            "fronts": "fronts", "anytime": "anytime", "min_objectives": "min_objectives",
            "boxes": "boxes", "eaf": "eaf", "eaf_diff": "eaf_diff", "trajectory": "trajectory",
            "arm": "arm", "ecdf": "ecdf", "feasibility": "feasibility", "cd": "cd",
        }.items()
    },
    **{
        name: ("benchmark.analysis.selection", name)
        for name in ("ranked_algorithms", "best_median_runs", "eaf_runs", "solution")
    },
    **{
        name: ("benchmark.reporting", name)
        for name in (
            "write_report", "write_suite_tables", "save_plots", "save_suite_plots",
            "auc_by_groups",
        )
    },
    "default_budgets": ("benchmark._moved", "default_budgets"),
    "first_generation": ("benchmark._moved", "first_generation"),
    "group_columns": ("benchmark._moved", "group_columns"),
}  # fmt: skip


def default_budgets(results: Results) -> list[int]:
    return aggregates.default_budgets(results.budget())


def first_generation(results: Results) -> float:
    return aggregates.first_generation(results.runtimes())


def group_columns(results: Results) -> list[str]:
    return aggregates.group_columns(results.problem_groups())


def forward(results: Results, name: str) -> Any:
    """``Results.name`` for a moved ``name``: the function that replaces it, bound to
    ``results``, with a ``DeprecationWarning``; any other name raises ``AttributeError``."""
    moved = MOVED.get(name)
    if moved is None:
        raise AttributeError(f"{type(results).__name__!r} object has no attribute {name!r}")
    module, function = moved
    warnings.warn(
        f"Results.{name} is deprecated; use {module}.{function}(results, ...)",
        DeprecationWarning,
        stacklevel=3,
    )
    return functools.partial(getattr(importlib.import_module(module), function), results)
