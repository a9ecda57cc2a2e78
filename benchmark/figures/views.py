"""The figures of an experiment: functions of its :class:`~benchmark.results.Results`.

Each function reads the tables (and, for the attainment functions and the solutions, the
arrays) of ``results`` and draws them with the figure functions of this package; it returns
the ``Figure`` and never shows or saves it. The figure table (:mod:`.builtin`) draws with
these, so ``bench plot``, the HTML page and a notebook draw the same pictures::

    from benchmark import open_results
    from benchmark.figures import views

    results = open_results(None, "cmp")
    views.fronts(results, "zdt1").savefig("fronts.png")

``problem`` is a label of ``results.problems()`` (``None``: the only one).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..analysis import selection
from ..analysis.report import algorithm_label, problem_label
from ..analysis.statistics import ALPHA
from .table import NotDrawn

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..results import Results

__all__ = [
    "anytime",
    "arm",
    "boxes",
    "cd",
    "eaf",
    "eaf_diff",
    "ecdf",
    "feasibility",
    "fronts",
    "min_objectives",
    "trajectory",
]


def _labels(results: Results, label: str) -> list[str]:
    from .objectives import objective_labels

    m = int(results.reference_sets()[label].points.shape[1])
    return objective_labels(selection.members(results, label)[0], m)


def fronts(results: Results, problem: str | None = None, *, runs: str = "best") -> Figure:
    """The feasible fronts of every algorithm: its best-median run, or ``runs="all"``."""
    from .objectives import fronts_figure

    if runs not in ("best", "all"):
        raise ValueError(f"runs={runs!r}; use 'best' or 'all'")
    label = selection.choose_problem(results, problem)
    chosen = (
        selection.members(results, label)
        if runs == "all"
        else selection.best_median_runs(results, label).values()
    )
    found: dict[str, list[np.ndarray]] = {}
    for r in chosen:
        found.setdefault(algorithm_label(r), []).append(r.objectives())
    return fronts_figure(found, _labels(results, label), f"{label}: feasible non-dominated fronts")


def anytime(results: Results, problem: str | None = None) -> Figure:
    """Normalised hypervolume against evaluations, median and IQR over seeds."""
    from .objectives import anytime_figure

    label = selection.choose_problem(results, problem)
    frame = results.anytime()
    return anytime_figure(frame[frame.problem == label], f"{label}: median and IQR over seeds")


def min_objectives(results: Results, problem: str | None = None) -> Figure:
    """The minimum of each objective in the archive against evaluations (the paper's Fig. 6)."""
    from .objectives import min_objectives_figure

    label = selection.choose_problem(results, problem)
    frame = results.anytime()
    return min_objectives_figure(
        frame[frame.problem == label],
        _labels(results, label),
        f"{label}: minimum objective values in the archive (median over seeds)",
    )


def boxes(results: Results, problem: str | None = None) -> Figure:
    """Every indicator over seeds, per algorithm."""
    from .objectives import boxes_figure

    return boxes_figure(results.tidy(), selection.choose_problem(results, problem))


def _eaf(results: Results, label: str) -> dict[str, list[np.ndarray]]:
    """The attainment runs of ``label``, or :class:`NotDrawn` when none has a feasible point."""
    groups = selection.eaf_runs(results, label)
    if not any(len(f) for runs in groups.values() for f in runs):
        raise NotDrawn(f"no run on {label} has a feasible point: no attainment to draw")
    return groups


def eaf(
    results: Results,
    problem: str | None = None,
    *,
    bounds: tuple[Sequence[float], Sequence[float]] | None = None,
) -> Figure:
    """The best, median and worst attainment surfaces of every algorithm over its runs
    (one row per pair of objectives for three), in raw objective units; ``bounds``
    (lower, upper), each (m,), fixes the axes. Levels: see
    :mod:`benchmark.analysis.attainment`."""
    from ..analysis import attainment
    from .attainment import attainment_figure

    label = selection.choose_problem(results, problem)
    groups = _eaf(results, label)
    m = int(results.reference_sets()[label].points.shape[1])
    surfaces = {alg: attainment.pairwise_surfaces(runs, m=m) for alg, runs in groups.items()}
    return attainment_figure(
        surfaces,
        _labels(results, label),
        f"{label}: attainment surfaces over runs (best, median, worst)",
        bounds=bounds,
    )


def eaf_diff(
    results: Results,
    problem: str | None = None,
    a: str | None = None,
    b: str | None = None,
    *,
    bounds: tuple[Sequence[float], Sequence[float]] | None = None,
) -> Figure:
    """Where algorithm ``a`` attains more often than ``b`` (left) and the reverse (right),
    per pair of objectives; default: the first two algorithms by label (``b`` defaults to
    the first one other than ``a``)."""
    from ..analysis import attainment
    from .attainment import eafdiff_figure

    label = selection.choose_problem(results, problem)
    groups = _eaf(results, label)
    algs = sorted(groups)
    if len(algs) < 2:
        raise ValueError(
            f"an EAF difference compares two algorithms; {label} has runs of {', '.join(algs)} only"
        )
    for name in (a, b):
        if name is not None and name not in groups:
            raise ValueError(f"algorithm {name!r} has no runs on {label}; one of {', '.join(algs)}")
    a = algs[0] if a is None else a
    b = next(x for x in algs if x != a) if b is None else b
    if a == b:
        raise ValueError(f"a={a!r} and b={b!r}: choose two different algorithms")
    m = int(results.reference_sets()[label].points.shape[1])
    return eafdiff_figure(
        attainment.pairwise_differences(groups[a], groups[b], m=m),
        _labels(results, label),
        (a, b),
        f"{label}: EAF differences, {a} vs {b}",
        bounds=bounds,
    )


def _solution_figure(
    results: Results,
    draw: Callable[[Any, np.ndarray, str], Figure],
    problem: str | None,
    algorithm: str | None,
    seed: int | None,
    pick: str,
) -> Figure:
    from . import robot

    run, x = selection.solution(results, problem, algorithm, seed=seed, pick=pick)
    title = f"{problem_label(run)} {algorithm_label(run)} seed {run.config.seed_index} {pick}"
    return draw(robot.problem_of(run), x, title)


def trajectory(
    results: Results,
    problem: str | None = None,
    algorithm: str | None = None,
    *,
    seed: int | None = None,
    pick: str = "knee",
) -> Figure:
    """Joint angles, rates, jerks, end-effector pose and clearances over time of a chosen
    solution (robot problems, whose problem object can simulate; the solution as
    :func:`benchmark.analysis.selection.solution` picks it)."""
    from . import robot

    return _solution_figure(results, robot.trajectory_figure, problem, algorithm, seed, pick)


def arm(
    results: Results,
    problem: str | None = None,
    algorithm: str | None = None,
    *,
    seed: int | None = None,
    pick: str = "knee",
) -> Figure:
    """Snapshots of the arm along a chosen solution's motion, with the obstacles."""
    from . import robot

    return _solution_figure(results, robot.arm_figure, problem, algorithm, seed, pick)


def ecdf(results: Results, by: str | None = None, axis: str = "evaluations") -> Figure:
    """The runtime ECDFs of ``results.ecdf(by, axis)``, one panel per group; the evaluation
    axis runs from the first generation to the budget."""
    from ..analysis.aggregates import first_generation
    from .ecdf import ecdf_figure

    table = results.ecdf(by, axis)
    if axis != "evaluations":
        return ecdf_figure(table, by=by, axis=axis)
    start = first_generation(results.runtimes())
    return ecdf_figure(table, by=by, axis=axis, budget=results.budget(), start=start)


def feasibility(results: Results, by: str | None = None) -> Figure:
    """The feasibility curves of ``results.feasibility(by)``, one panel per group."""
    from .ecdf import feasibility_figure

    return feasibility_figure(results.feasibility(by), by=by, budget=results.budget())


def cd(results: Results, indicator: str = "hv", alpha: float = ALPHA) -> Figure:
    """The critical-difference diagram of ``results.ranked(indicator, alpha)``."""
    from .ranking import cd_figure

    return cd_figure(results.ranked(indicator, alpha))
