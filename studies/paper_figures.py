"""The figures of Liu et al. (2022), Sect. 6, drawn from our runs: functions of data that
return a matplotlib ``Figure`` (``python -m studies reproduce`` saves them; see
:mod:`studies.reproduction`).

* :func:`min_objectives_over_flights` — Fig. 6, the minimum of each objective per iteration,
  median and interquartile band over seeds;
* :func:`front_with_swarm` — Fig. 7, the final front with the last swarm's particles split into
  those that avoid the obstacle (red, as in the paper) and those that do not (blue);
* :func:`clearances` — Fig. 8, the clearance of each link to the obstacle over time;
* Fig. 9 is :func:`benchmark.figures.robot.arm_figure` (true to scale);
* :func:`end_effector_pose` — Fig. 10; :func:`joint_angles` — Fig. 11;
  :func:`joint_velocities` — Fig. 12 (with the joint limits).

Each solution figure takes a mapping ``{"S2": Simulation, "S3": Simulation}`` and draws one
panel per solution, as the paper does.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from benchmark.figures.objectives import front_range
from problems.planning.problem import Simulation

#: the paper's colours of Fig. 7: feasible (obstacle avoided) red, colliding blue
FEASIBLE_COLOR, COLLIDING_COLOR = "tab:red", "tab:blue"


def min_objectives_over_flights(frame: pd.DataFrame, labels: Sequence[str], pop: int) -> Figure:
    """Fig. 6: per objective, the median over seeds of the archive's minimum after each
    flight, with the interquartile band. ``frame`` has one row per (seed, checkpoint) with
    ``n_eval`` and ``min_f0..``; iteration = n_eval / pop − 1 (0 = the initial swarm)."""
    cols = sorted(c for c in frame.columns if c.startswith("min_f"))
    fig = Figure(figsize=(4.4 * len(cols), 3.6))
    axes = np.atleast_1d(fig.subplots(1, len(cols)))
    for ax, col, name in zip(axes, cols, labels, strict=False):
        by = frame.groupby("n_eval")[col]
        q = by.quantile([0.25, 0.5, 0.75]).unstack()
        it = q.index.to_numpy() / pop - 1
        ax.plot(it, q[0.5], color="k", lw=1.4, label="median over seeds")
        ax.fill_between(it, q[0.25], q[0.75], color="0.6", alpha=0.4, label="IQR")
        ax.set_xlabel("iteration (flight)")
        ax.set_ylabel(f"minimum {name}")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"minimum objective values during the iterations ({frame.seed.nunique()} seeds)")
    fig.tight_layout()
    return fig


def front_with_swarm(
    front: np.ndarray,
    swarm_f: np.ndarray | None,
    swarm_collides: np.ndarray | None,
    labels: Sequence[str],
    title: str = "",
) -> Figure:
    """Fig. 7: the front ``front`` (k, 3) in 3-D and as f2 against f3, with the last swarm's
    particles ``swarm_f`` (n, 3) split by ``swarm_collides`` (n,) bool. The paper's axes are
    linear; its blue particles carry the collision penalty λ2 in f1. The axes show the front
    and the particles near it (:func:`_near_front`); the others, e.g. of a diverging motion
    whose f3 reaches 1e90, sit on the border, counted in the legend."""
    fig = Figure(figsize=(11.5, 4.8))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax = fig.add_subplot(1, 2, 2)
    groups: list[tuple[np.ndarray, dict[str, Any], str]] = []
    if swarm_f is not None and swarm_collides is not None and len(swarm_f):
        for mask, color, what in (
            (~swarm_collides, FEASIBLE_COLOR, "last swarm, obstacle avoided"),
            (swarm_collides, COLLIDING_COLOR, "last swarm, collides"),
        ):
            groups.append((swarm_f[mask], {"s": 5, "color": color, "alpha": 0.35}, what))
    groups.append((front, {"s": 14, "color": "k", "marker": "x"}, "front"))
    if not len(front) and not any(len(g[0]) for g in groups):
        return fig
    shown = front_range(_near_front(front, [g[0] for g in groups[:-1]]))
    for pts, kw, what in groups:
        if not len(pts):
            continue
        xyz, moved3 = shown.clip(pts, (0, 1, 2))
        xy = xyz[:, 1:]  # the f2-f3 plane of the same clipped points
        beyond = int(moved3.sum())
        note = f", {beyond} beyond the range (on the border)" if beyond else ""
        ax3.scatter(xyz[:, 0], xyz[:, 1], xyz[:, 2], **kw)
        ax.scatter(xy[:, 0], xy[:, 1], label=f"{what} ({len(pts)}{note})", **kw)
    ax3.set_xlim(*shown.axis[0])
    ax3.set_ylim(*shown.axis[1])
    ax3.set_zlim(*shown.axis[2])
    ax.set_xlim(*shown.axis[1])
    ax.set_ylim(*shown.axis[2])
    ax3.set_xlabel(labels[0], fontsize=7)
    ax3.set_ylabel(labels[1], fontsize=7)
    ax3.set_zlabel(labels[2], fontsize=7)
    ax.set_xlabel(labels[1])
    ax.set_ylabel(labels[2])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle(title or "Pareto front and the last swarm")
    return fig


def _near_front(front: np.ndarray, swarms: Sequence[np.ndarray], widths: float = 2.0) -> np.ndarray:
    """The front (k, m) and the swarm particles within ``widths`` times the front's span of
    it in every objective: the points that set Fig. 7's axes."""
    if not len(front):
        return np.vstack([s for s in swarms if len(s)])
    lo, hi = front.min(axis=0), front.max(axis=0)
    span = np.where(hi > lo, hi - lo, np.abs(hi) + 1e-12)
    near = [
        s[np.all((s >= lo - widths * span) & (s <= hi + widths * span), axis=1)]
        for s in swarms
        if len(s)
    ]
    return np.vstack([front, *near])


def _panels(sims: Mapping[str, Simulation], height: float = 3.4) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=(6.2 * len(sims), height))
    return fig, np.atleast_1d(fig.subplots(1, len(sims), squeeze=False)[0])


def clearances(sims: Mapping[str, Simulation]) -> Figure:
    """Fig. 8: the clearance (m) of every link to the obstacle over time, per solution."""
    fig, axes = _panels(sims)
    for ax, (name, sim) in zip(axes, sims.items(), strict=True):
        for k, link in enumerate(sim.link_names):
            ax.plot(sim.t, sim.link_clearance[:, k], label=link)
        i = int(np.argmin(sim.clearance))
        ax.plot(sim.t[i], sim.clearance[i], "k*", ms=9, label=f"d_min = {sim.clearance[i]:.4f} m")
        ax.axhline(0, color="r", lw=0.8)
        ax.set_title(name)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("clearance to the obstacle (m)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def end_effector_pose(sims: Mapping[str, Simulation]) -> Figure:
    """Fig. 10: end-effector position (m) and roll-pitch-yaw (deg) over time, per solution
    (rows: position, orientation)."""
    fig = Figure(figsize=(6.2 * len(sims), 6.4))
    axes = fig.subplots(2, len(sims), squeeze=False)
    for col, (name, sim) in enumerate(sims.items()):
        for k, axis in enumerate("xyz"):
            axes[0, col].plot(sim.t, sim.ee_position[:, k], label=axis)
        for k, angle in enumerate(("roll α", "pitch β", "yaw γ")):
            axes[1, col].plot(sim.t, np.rad2deg(sim.ee_rpy[:, k]), label=angle)
        axes[0, col].set_title(f"{name}: position")
        axes[1, col].set_title(f"{name}: orientation")
        axes[0, col].set_ylabel("position (m)")
        axes[1, col].set_ylabel("angle (deg)")
    for ax in axes.ravel():
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _limit_lines(ax: object, q_min: np.ndarray, q_max: np.ndarray) -> None:
    lo, hi = np.unique(np.rad2deg(q_min)), np.unique(np.rad2deg(q_max))
    for value in (*lo, *hi):
        ax.axhline(value, color="k", ls=":", lw=0.9)  # type: ignore[attr-defined]


def _joint_panels(
    sims: Mapping[str, Simulation], series: str, ylabel: str, limits: tuple | None = None
) -> Figure:
    """One panel per solution of a per-joint time series (``q`` or ``qd``, drawn in degrees)."""
    fig, axes = _panels(sims, 3.8)
    for ax, (name, sim) in zip(axes, sims.items(), strict=True):
        values = getattr(sim, series)
        ax.plot(sim.t, np.rad2deg(values))
        if limits is not None:
            _limit_lines(ax, *limits)
        ax.set_title(name)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend([f"q{i + 1}" for i in range(values.shape[1])], fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def joint_angles(sims: Mapping[str, Simulation], q_min: np.ndarray, q_max: np.ndarray) -> Figure:
    """Fig. 11: joint angles (deg) over time with the joint limits (dotted), per solution."""
    return _joint_panels(sims, "q", "joint angle (deg)", (q_min, q_max))


def joint_velocities(sims: Mapping[str, Simulation]) -> Figure:
    """Fig. 12: joint angular velocities (deg/s) over time, per solution."""
    return _joint_panels(sims, "qd", "joint velocity (deg/s)")
