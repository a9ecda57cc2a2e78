"""The figure functions under their former address (``benchmark.figures.plots``), kept so
that code written against it keeps working; new code imports from the module that does the
job:

* :mod:`benchmark.figures.output` — saving (PNG and PDF, cropped) and file-name stems;
* :mod:`benchmark.figures.objectives` — fronts, anytime curves, minimum objectives, boxes;
* :mod:`benchmark.figures.robot` — trajectories and arm snapshots (with the rollout cache);
* :mod:`benchmark.analysis.selection` — which run is the best-median one, knee / min-fN picks;
* :mod:`benchmark.analysis.anytime` — the anytime table the curves are drawn from.
"""

from __future__ import annotations

from ..analysis.anytime import anytime_frames
from ..analysis.selection import best_median_runs, pick_solution
from .objectives import (
    FRONT_CORE_PERCENTILES,
    FRONT_PAD,
    FRONT_REACH,
    FrontRange,
    anytime_figure,
    boxes_figure,
    front_range,
    fronts_figure,
    min_objectives_figure,
    objective_labels,
)
from .output import PAD_INCHES, PNG_DPI, save_figure, slug
from .robot import arm_figure, arm_node_positions, problem_of, simulation, trajectory_figure

__all__ = [
    "FRONT_CORE_PERCENTILES",
    "FRONT_PAD",
    "FRONT_REACH",
    "PAD_INCHES",
    "PNG_DPI",
    "FrontRange",
    "anytime_figure",
    "anytime_frames",
    "arm_figure",
    "arm_node_positions",
    "best_median_runs",
    "boxes_figure",
    "front_range",
    "fronts_figure",
    "min_objectives_figure",
    "objective_labels",
    "pick_solution",
    "problem_of",
    "save_figure",
    "simulation",
    "slug",
    "trajectory_figure",
]
