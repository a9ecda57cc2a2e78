"""Figures of robot motions: the trajectory of one solution over time (joint angles, rates,
jerks, end-effector pose, clearances: the paper's Figs. 8, 10-12) and snapshots of the arm
with the obstacles at true scale (Fig. 9), its links between the collision nodes the
clearance is computed from. Functions of data that return a matplotlib ``Figure``, never
touching pyplot's global state.

The rollouts they draw come from :func:`simulation`, a small locked cache, so the trajectory
and arm figures of one solution show the same rollout without running it twice; the problems
come from :func:`problem_of`, rebuilt from a run's stored options.
"""

from __future__ import annotations

import functools
import json
import threading
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import casadi as ca
import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, MultipleLocator

import problems
from problems.planning.problem import Simulation, TrajectoryProblem
from problems.planning.scene import box_axes
from problems.planning.settings import Box, CapsuleObstacle, Obstacle, PlanningSettings, Sphere
from problems.robot.kinematics import forward_kinematics, node_positions
from problems.robot.model import RobotModel
from problems.robot.trig import sincos_for

from .. import plugins
from ..store import StoredRun, as_tuples
from .table import NotDrawn


@functools.lru_cache(maxsize=8)
def _robot_problem(name: str, options_json: str) -> Any:
    """One problem object (and so one VM trace function) per configuration, reused."""
    return problems.get_problem(name, **as_tuples(json.loads(options_json)))


def problem_of(run: StoredRun) -> Any:
    """The run's problem, rebuilt from its stored options (cached per configuration)."""
    cfg = run.config.problem
    plugins.resolve("problems", cfg.name)
    return _robot_problem(cfg.name, json.dumps(dict(cfg.options), sort_keys=True))


#: Simulations kept for the figures of one solution: (problem, x bytes) -> (problem, sim).
_SIMULATIONS: OrderedDict[tuple[int, bytes], tuple[TrajectoryProblem, Simulation]] = OrderedDict()
_SIMULATIONS_LOCK = threading.Lock()
_SIMULATIONS_KEPT = 8


def simulation(problem: TrajectoryProblem, x: np.ndarray) -> Simulation:
    """``problem.simulate(x)`` for ``x`` (n_var,), remembered for the last few (problem, x)
    pairs: ``bench plot`` draws a trajectory and an arm figure of each solution, and the two
    must show the same rollout without running it twice. The entry keeps the problem alive,
    so its ``id`` in the key cannot be reused by another object while it is cached."""
    xi = np.ascontiguousarray(x, dtype=float).ravel()
    key = (id(problem), xi.tobytes())
    with _SIMULATIONS_LOCK:
        hit = _SIMULATIONS.get(key)
        if hit is not None and hit[0] is problem:
            _SIMULATIONS.move_to_end(key)
            return hit[1]
    sim = problem.simulate(xi)
    with _SIMULATIONS_LOCK:
        _SIMULATIONS[key] = (problem, sim)
        while len(_SIMULATIONS) > _SIMULATIONS_KEPT:
            _SIMULATIONS.popitem(last=False)
    return sim


def _solution_simulation(
    problem: TrajectoryProblem, x: np.ndarray, sim: Simulation | None
) -> Simulation:
    if not isinstance(problem, TrajectoryProblem):
        # a problem tagged robot that cannot simulate: a note on the page, not a crash
        raise NotDrawn(f"{problem!r} is not a trajectory problem: no trajectory to draw")
    if sim is None:
        return simulation(problem, x)
    if not np.array_equal(sim.x, np.asarray(x, dtype=float).ravel()):
        raise ValueError(
            f"sim is the rollout of x={sim.x.tolist()}, not of x={np.asarray(x).tolist()}; "
            "pass the simulation of the same decision vector (or none)"
        )
    return sim


def trajectory_figure(
    problem: TrajectoryProblem, x: np.ndarray, title: str = "", *, sim: Simulation | None = None
) -> Figure:
    """Joint angles with the limits, rates, jerks, end-effector position and orientation
    against the target, and link clearances over time (the paper's Figs. 8, 10-12) for one
    decision vector ``x`` (n_var,). ``sim`` is ``problem.simulate(x)`` if already computed.

    Joint limits are dotted lines: one black pair when every joint has the same limits,
    otherwise each joint's pair in that joint's colour."""
    sim = _solution_simulation(problem, x, sim)
    fig = Figure(figsize=(15, 7.5))
    axes = fig.subplots(2, 3)
    t = sim.t
    ax = axes[0, 0]
    joints = ax.plot(t, np.rad2deg(sim.q))
    ax.set_ylabel("joint angle (deg); dotted: limits")
    q_min, q_max = problem.robot.q_min, problem.robot.q_max
    if np.all(q_min == q_min[0]) and np.all(q_max == q_max[0]):
        for limit in (q_min[0], q_max[0]):
            if np.isfinite(limit):
                ax.axhline(np.rad2deg(limit), color="k", ls=":", lw=0.8)
    else:  # a shared colour would not say whose limit a line is
        for line, lo, hi in zip(joints, q_min, q_max, strict=True):
            for limit in (lo, hi):
                if np.isfinite(limit):  # a continuous joint has none
                    ax.axhline(np.rad2deg(limit), color=line.get_color(), ls=":", lw=0.9)
    ax.legend(joints, [f"q{i + 1}" for i in range(sim.q.shape[1])], fontsize=7, ncol=2)
    rates = axes[0, 1].plot(t, np.rad2deg(sim.qd))
    v_max = problem.robot.velocity_max
    if np.isfinite(v_max).any():  # the speed limits of g4, in each joint's colour
        for line, limit in zip(rates, v_max, strict=True):
            if np.isfinite(limit):
                for sign in (-1, 1):
                    axes[0, 1].axhline(
                        sign * np.rad2deg(limit), color=line.get_color(), ls=":", lw=0.9
                    )
        axes[0, 1].set_ylabel("joint rate (deg/s); dotted: limits")
    else:
        axes[0, 1].set_ylabel("joint rate (deg/s)")
    axes[0, 2].plot(t, sim.qddd)
    axes[0, 2].set_ylabel("joint jerk (rad/s³)")
    for k, name in enumerate("xyz"):
        line = axes[1, 0].plot(t, sim.ee_position[:, k], label=name)[0]
        axes[1, 0].plot(t, sim.target_position[:, k], ls="--", lw=0.8, color=line.get_color())
    axes[1, 0].set_ylabel("end-effector position (m); dashed: target")
    axes[1, 0].legend(fontsize=7)
    # roll-pitch-yaw of the achieved pose on the target's branch: near ±180° the two can sit
    # 360° apart while the poses agree
    achieved = sim.target_rpy + (sim.ee_rpy - sim.target_rpy + np.pi) % (2 * np.pi) - np.pi
    for k, name in enumerate("αβγ"):
        line = axes[1, 1].plot(t, np.rad2deg(achieved[:, k]), label=name)[0]
        axes[1, 1].plot(
            t, np.rad2deg(sim.target_rpy[:, k]), ls="--", lw=0.8, color=line.get_color()
        )
    axes[1, 1].set_ylabel("end-effector roll/pitch/yaw (deg); dashed: target")
    axes[1, 1].legend(fontsize=7)
    axes[1, 2].plot(t, sim.link_clearance)
    axes[1, 2].axhline(0, color="r", lw=0.8)
    axes[1, 2].set_ylabel("clearance to the obstacle (m)")
    axes[1, 2].legend(list(sim.link_names), fontsize=7)
    for a in axes.ravel():
        a.set_xlabel("time (s)")
        a.grid(alpha=0.3)
    fig.suptitle(
        f"{title}: F = {np.array2string(sim.F, precision=4)}, d_min = {sim.clearance.min():.4f} m"
    )
    return fig


@functools.lru_cache(maxsize=16)
def _node_function(robot: RobotModel, numerics: int) -> ca.Function:
    """``q (n) -> P (3 × n_nodes)``: the collision nodes (base frame, m) in ``robot.nodes``
    order, built by the rollout's own code (:func:`problems.planning.point.ik_point`: the
    numerics' sin/cos, :func:`forward_kinematics`, :func:`node_positions`),
    so the figure draws the links exactly where the clearance is measured."""
    q = ca.SX.sym("q", robot.n_joints)
    nodes = node_positions(robot, forward_kinematics(robot, q, sincos_for(numerics)))
    return ca.Function("arm_nodes", [q], [ca.horzcat(*(nodes[nd.name] for nd in robot.nodes))])


def arm_node_positions(
    problem_or_robot: TrajectoryProblem | RobotModel, q: np.ndarray
) -> dict[str, np.ndarray]:
    """Base-frame position (m) of every collision node, by name, at joint angles ``q`` (rad):
    (n,) gives (3,) per node, (k, n) gives (k, 3).

    A node's offset is expressed in its frame's own axes (``p_frame + R_frame @ offset``), as
    in the clearance the rollout computes; with a problem, its sin/cos numerics are used too,
    with a bare robot those of the default :class:`PlanningSettings`."""
    if isinstance(problem_or_robot, TrajectoryProblem):
        robot, numerics = problem_or_robot.robot, problem_or_robot.settings.numerics
    else:
        robot, numerics = problem_or_robot, PlanningSettings().numerics
    qs = np.asarray(q, dtype=float)
    if qs.shape[-1] != robot.n_joints or qs.ndim not in (1, 2):
        raise ValueError(
            f"q has shape {qs.shape}; expected ({robot.n_joints},) or (k, {robot.n_joints}) "
            f"joint angles of {robot.name!r} in rad"
        )
    fn = _node_function(robot, numerics)
    rows = np.stack([np.array(fn(row), dtype=float).T for row in np.atleast_2d(qs)])
    names = [nd.name for nd in robot.nodes]
    return {name: (rows[:, k] if qs.ndim == 2 else rows[0, k]) for k, name in enumerate(names)}


def arm_figure(
    problem: TrajectoryProblem,
    x: np.ndarray,
    title: str = "",
    snapshots: int = 6,
    *,
    sim: Simulation | None = None,
) -> Figure:
    """Snapshots of the arm's capsule axes along the motion of decision vector ``x`` (n_var,),
    the tool path and the obstacles (the paper's Fig. 9), in metres at true scale: the three
    axes have the same metres per unit of length, so a sphere looks like a sphere. ``sim``
    is ``problem.simulate(x)`` if already computed."""
    sim = _solution_simulation(problem, x, sim)
    robot = problem.robot
    fig = Figure(figsize=(7, 7))
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim.t) - 1, snapshots).astype(int)
    nodes = arm_node_positions(problem, sim.q[idx])
    cmap = mpl.colormaps["viridis"]
    for k, n in enumerate(idx):
        c = cmap(k / max(1, snapshots - 1))
        for cap in robot.capsules:
            a, b = nodes[cap.start][k], nodes[cap.end][k]
            ax.plot(
                *zip(a, b, strict=True),
                color=c,
                lw=3,
                label=f"t = {sim.t[n]:.3g} s" if cap is robot.capsules[0] else None,
            )
    ax.plot(*sim.ee_position.T, color="k", lw=1, ls="--", label="tool path")
    draw_obstacles(ax, problem.settings.obstacles)
    radius = max([c.radius for c in robot.capsules] + [s.radius for s in robot.spheres] + [0.0])
    points = [*nodes.values(), sim.ee_position, obstacle_points(problem.settings.obstacles)]
    true_scale(ax, np.vstack(points), radius)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{title}: arm snapshots and obstacle, true scale")
    return fig


def _box_corners(box: Box) -> np.ndarray:
    """The 8 corners (8, 3) m of a box obstacle (its rounding left out)."""
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
    local = signs * (0.5 * np.asarray(box.size, dtype=float))
    return np.asarray(box.center, dtype=float) + local @ box_axes(box).T


def _draw_box(ax: Any, box: Box, color: str) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    c = _box_corners(box)  # corner index = 4·i + 2·j + k for the signs of the three axes
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    ax.add_collection3d(Poly3DCollection([c[f] for f in faces], color=color, alpha=0.35, lw=0))


def draw_obstacles(ax: Any, obstacles: Sequence[Obstacle], color: str = "r") -> None:
    """Draw spheres, capsules and boxes (m) as translucent surfaces on the 3-D axes ``ax``."""
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    ball = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    for obs in obstacles:
        if isinstance(obs, Box):
            _draw_box(ax, obs, color)
            continue
        ends = [obs.center] if isinstance(obs, Sphere) else [obs.start, obs.end]
        for c in ends:
            x, y, z = np.asarray(c)[:, None, None] + obs.radius * ball
            ax.plot_surface(x, y, z, color=color, alpha=0.35, lw=0)
        if isinstance(obs, CapsuleObstacle):
            a, b = np.asarray(obs.start), np.asarray(obs.end)
            axis = b - a
            if np.linalg.norm(axis) == 0:
                continue
            e = axis / np.linalg.norm(axis)
            n1 = np.cross(e, [1.0, 0.0, 0.0] if abs(e[0]) < 0.9 else [0.0, 1.0, 0.0])
            n1 /= np.linalg.norm(n1)
            n2 = np.cross(e, n1)
            phi, s = np.mgrid[0 : 2 * np.pi : 24j, 0:1:2j]
            ring = obs.radius * (
                np.cos(phi)[None] * n1[:, None, None] + np.sin(phi)[None] * n2[:, None, None]
            )
            x, y, z = a[:, None, None] + s[None] * axis[:, None, None] + ring
            ax.plot_surface(x, y, z, color=color, alpha=0.35, lw=0)


def obstacle_points(obstacles: Sequence[Obstacle]) -> np.ndarray:
    """Points (k, 3) m whose bounding box holds every obstacle (for the axes' limits)."""
    box = np.vstack([-np.eye(3), np.eye(3)])
    ends = []
    for o in obstacles:
        if isinstance(o, Box):
            ends += [corner + o.radius * box for corner in _box_corners(o)]
            continue
        ends += [
            np.asarray(c) + o.radius * box
            for c in ([o.center] if isinstance(o, Sphere) else [o.start, o.end])
        ]
    return np.vstack(ends)


def true_scale(ax: Any, cloud: np.ndarray, radius: float) -> None:
    """Limits of the 3-D axes ``ax`` around the points ``cloud`` (k, 3) m plus ``radius``
    (the links' thickness, which lines do not show), a box proportional to the limits' spans
    and one tick spacing on all three axes, so a sphere looks like a sphere and the grid cells
    are squares."""
    pad = radius + 0.03 * float(np.ptp(cloud, axis=0).max())
    lo, hi = cloud.min(axis=0) - pad, cloud.max(axis=0) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-6)))
    # the shortest side, which has room for the fewest labels, sets the spacing
    step = MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(0, float(np.min(hi - lo)))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MultipleLocator(float(step[1] - step[0])))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
