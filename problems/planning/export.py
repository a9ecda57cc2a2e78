"""A decoded rollout as a trajectory a controller can play.

:func:`samples` takes a :class:`~problems.planning.problem.Simulation` at the rollout's own
grid (N + 1 samples over ``[0, t_final]``) or resamples it at a fixed rate; :func:`table` lays
the samples out as columns ``t, q1..qn, qd1..qdn, qdd1..qddn, tau1..taun, d_min`` and
:func:`joint_trajectory` in the layout of ROS's ``trajectory_msgs/JointTrajectory``
(``joint_names``; ``points`` with ``positions``, ``velocities``, ``accelerations``, ``effort``
and ``time_from_start`` as ``{"sec", "nanosec"}``). Units: s, rad, rad/s, rad/s², N·m, m.

Resampling at ``rate`` Hz puts samples at ``0, 1/rate, 2/rate, …`` and adds ``t_final`` when
it is not on that grid, so the motion ends where the rollout ends. Each of q, q̇ and q̈ is a
cubic Hermite spline through the rollout's samples with the rollout's own next derivative as
its slope (q with q̇, q̇ with q̈, q̈ with the jerk), so the exported velocities are the
derivatives of the exported positions at the rollout's samples; torque and clearance are
interpolated linearly. Only the rollout's own samples are what the problem's constraints
checked: between them, the clearance column is an interpolation, not a measurement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .problem import Simulation

#: the trajectory's quantities, each (k, n) but the clearance (k,), in the order of the table
QUANTITIES = ("q", "qd", "qdd", "tau")


@dataclass(frozen=True)
class Samples:
    """A trajectory at k times: ``t`` (k,) s; ``q`` rad, ``qd`` rad/s, ``qdd`` rad/s² and
    ``tau`` N·m, each (k, n); ``d_min`` (k,) m, the smallest clearance of any link."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    d_min: np.ndarray

    @property
    def n_joints(self) -> int:
        return int(self.q.shape[1])


def check_rate(rate: float) -> None:
    """``ValueError`` for a resampling rate (Hz) that is not positive and finite."""
    if not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate={rate!r} Hz; give a positive number of samples per second")


def sample_times(t_final: float, rate: float) -> np.ndarray:
    """``0, 1/rate, …`` up to ``t_final`` (s), with ``t_final`` itself added when it is not
    on that grid; ``ValueError`` for a bad rate (:func:`check_rate`)."""
    check_rate(rate)
    steps = math.floor(t_final * rate + 1e-9)
    t = np.arange(steps + 1) / rate
    if t_final - t[-1] > 1e-9 / rate:
        t = np.r_[t, t_final]
    return t


def samples(sim: Simulation, rate: float | None = None) -> Samples:
    """The trajectory of ``sim`` at its own grid (``rate`` None) or at ``rate`` Hz (see the
    module docstring for how it is resampled)."""
    own = Samples(sim.t, sim.q, sim.qd, sim.qdd, sim.tau, sim.clearance)
    if rate is None:
        return own
    from scipy.interpolate import CubicHermiteSpline

    t = sample_times(float(sim.t[-1]), rate)

    def spline(values: np.ndarray, slopes: np.ndarray) -> np.ndarray:
        return np.asarray(CubicHermiteSpline(sim.t, values, slopes, axis=0)(t))

    def linear(values: np.ndarray) -> np.ndarray:
        if values.ndim == 1:
            return np.interp(t, sim.t, values)
        return np.column_stack([np.interp(t, sim.t, v) for v in values.T])

    return Samples(
        t=t,
        q=spline(sim.q, sim.qd),
        qd=spline(sim.qd, sim.qdd),
        qdd=spline(sim.qdd, sim.qddd),
        tau=linear(sim.tau),
        d_min=linear(sim.clearance),
    )


def columns(n_joints: int) -> list[str]:
    """The table's header: ``t, q1..qn, qd1..qdn, qdd1..qddn, tau1..taun, d_min``."""
    names = ["t"]
    for quantity in QUANTITIES:
        names += [f"{quantity}{j}" for j in range(1, n_joints + 1)]
    return [*names, "d_min"]


def table(s: Samples) -> np.ndarray:
    """The samples as rows (k, 2 + 4n) in the order of :func:`columns`."""
    return np.column_stack([s.t, s.q, s.qd, s.qdd, s.tau, s.d_min])


def joint_trajectory(s: Samples, joint_names: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """The samples as a ``trajectory_msgs/JointTrajectory`` message (a JSON-ready dict)."""
    if len(joint_names) != s.n_joints:
        raise ValueError(f"{len(joint_names)} joint names for a trajectory of {s.n_joints} joints")
    points = []
    for k, t in enumerate(s.t):
        ns = round(float(t) * 1e9)
        points.append(
            {
                "positions": s.q[k].tolist(),
                "velocities": s.qd[k].tolist(),
                "accelerations": s.qdd[k].tolist(),
                "effort": s.tau[k].tolist(),
                "time_from_start": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000},
            }
        )
    return {"joint_names": list(joint_names), "points": points}
