"""Figures drawn from stored runs, and the one table of them that ``bench plot``,
:func:`benchmark.reporting.save_plots` and the HTML page read; the figures of an
experiment's results are the functions of :mod:`.views`.

Add a figure to all three with :func:`register` (see ``docs/extending/figures.md``). The
figure functions live by job: :mod:`.output` (saving), :mod:`.objectives` (fronts, anytime
curves, boxes), :mod:`.attainment` (EAFs), :mod:`.robot` (trajectories, the arm) and
:mod:`.ecdf` (runtime ECDFs, feasibility), :mod:`.ranking` (the CD diagram) and :mod:`.views`
(each of them drawn from a ``Results``); importing this package imports none of them.
"""

from . import builtin as _builtin  # noqa: F401  (the built-in figures, registered on first use)
from .table import (
    DEFAULT_PICKS,
    PICKS,
    DrawFunction,
    Drawn,
    FigureEntry,
    NotDrawn,
    PlotOptions,
    ProblemRuns,
    Rendered,
    draw_all,
    draw_problem,
    entries,
    names,
    register,
    unregister,
)

__all__ = [
    "DEFAULT_PICKS",
    "PICKS",
    "DrawFunction",
    "Drawn",
    "FigureEntry",
    "NotDrawn",
    "PlotOptions",
    "ProblemRuns",
    "Rendered",
    "draw_all",
    "draw_problem",
    "entries",
    "names",
    "register",
    "unregister",
]
