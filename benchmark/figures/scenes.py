"""The scenes of a frozen trajectory suite at true scale: per arm and family, the nominal
scene and a few instances, each with the arm at its start pose, the obstacles (spheres and
capsules) and the tool path of the straight decision vector (docs/suite.md), or one robot problem's scene (:func:`problem_figure`). ``bench scenes``
writes them; functions of data that return a matplotlib ``Figure``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from problems.families import ARMS, nominal, straight_path
from problems.families.suite import Instance
from problems.planning.problem import TrajectoryProblem
from problems.planning.settings import PlanningSettings

from .robot import arm_node_positions, draw_obstacles, obstacle_points, true_scale


def _scene_axes(
    fig: Figure, where: int, n: int, arm: str, settings: PlanningSettings, title: str
) -> None:
    robot = ARMS[arm].build()
    _problem_axes(
        fig, where, n, TrajectoryProblem(robot, settings, backend="vm", name=title), title
    )


def _problem_axes(fig: Figure, where: int, n: int, problem: TrajectoryProblem, title: str) -> None:
    settings = problem.settings
    sim = problem.simulate(straight_path(problem))
    ax = fig.add_subplot(1, n, where, projection="3d")
    nodes = arm_node_positions(problem, settings.q_init)
    for cap in problem.robot.capsules:
        a, b = nodes[cap.start], nodes[cap.end]
        ax.plot(*zip(a, b, strict=True), color="tab:blue", lw=3)
    ax.plot(*sim.ee_position.T, color="k", lw=1, ls="--")
    ax.scatter(*settings.goal_position, color="k", marker="x")
    draw_obstacles(ax, settings.obstacles)
    radius = max([c.radius for c in problem.robot.capsules] + [0.0])
    cloud = np.vstack([*nodes.values(), sim.ee_position, obstacle_points(settings.obstacles)])
    true_scale(ax, cloud, radius)
    # seen from 40° off the horizontal normal of the path and a little above: the path shows
    # most of its length and obstacles side by side across it stay apart
    d = np.subtract(settings.goal_position, settings.start_position)
    ax.view_init(elev=25.0, azim=float(np.degrees(np.arctan2(d[0], -d[1]))) - 40.0)
    ax.set_title(f"{title}\nstraight path d_min {-sim.G[0]:+.3f} m", fontsize=9)


def family_figure(arm: str, family: str, instances: Sequence[Instance]) -> Figure:
    """The nominal scene of ``family`` on ``arm`` beside ``instances`` (drawn from it): the
    arm (blue, its links' axes) at the start pose, the obstacles (red), the straight
    decision vector's tool path (dashed) and the goal (×), in metres at true scale."""
    n = 1 + len(instances)
    fig = Figure(figsize=(4.2 * n, 4.6))
    _scene_axes(fig, 1, n, arm, nominal(arm, family), f"{arm}/{family}: nominal")
    for k, inst in enumerate(instances, start=2):
        _scene_axes(fig, k, n, arm, inst.settings, inst.id)
    fig.suptitle(
        f"{arm}/{family}: arm at the start pose, obstacles, straight tool path (true scale)"
    )
    return fig


def problem_figure(problem: TrajectoryProblem, title: str) -> Figure:
    """One robot problem's scene (a built-in one or a cell file's), drawn as a suite's are."""
    fig = Figure(figsize=(5.2, 4.8))
    _problem_axes(fig, 1, 1, problem, title)
    return fig
