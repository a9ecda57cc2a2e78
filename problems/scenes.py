"""The built-in robot problems as data: an arm and the task it is planned for.

A :class:`Scene` names an arm (built on demand, so the registry never needs the arm's data
files) and the :class:`~problems.planning.settings.PlanningSettings` that are the problem's
defaults; user options override single fields. The paper's scenes keep the settings' own
defaults (docs/spec.md §9). The Panda scenes are ours; every choice and its calibration is in
``docs/panda.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial

from .planning.settings import PlanningSettings, Sphere
from .robot.arms import panda_arm, paper_arm
from .robot.model import RobotModel


@dataclass(frozen=True)
class Scene:
    """A robot problem: ``arm()`` builds the robot, ``settings`` are the default task."""

    name: str
    description: str
    arm: Callable[[], RobotModel]
    settings: PlanningSettings


#: Panda motion time (s): a 0.56 m pick-and-place move with a quarter turn of the hand.
PANDA_T_FINAL = 1.2
#: The paper's gains were tuned for t_f = 40 s; the Panda's are scaled by 40 s / t_f so that
#: the CLIK's error decay and the null-space drift are the same over the motion (the IK ODE is
#: invariant under t → c·t with K_p → K_p/c, k → k/c).
_TIME_SCALE = 40.0 / PANDA_T_FINAL

#: The usual "ready" configuration of the Panda (deg) and where it puts panda_hand_tcp (m).
PANDA_READY_DEG = (0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0)
PANDA_READY_POSITION = (0.30689056659294117, 0.0, 0.4868820523028392)

PANDA_SETTINGS = PlanningSettings(
    t_final=PANDA_T_FINAL,
    kp=3.0 * _TIME_SCALE,
    k_null=-0.1 * _TIME_SCALE,
    obstacles=(Sphere((0.365, 0.229, 0.316), 0.047),),  # just below the straight path
    start_position=PANDA_READY_POSITION,
    start_rpy_deg=(180.0, 0.0, 0.0),  # gripper pointing down
    goal_position=(0.35, 0.5, 0.25),
    goal_rpy_deg=(180.0, 0.0, 90.0),
    q_init_deg=PANDA_READY_DEG,
    joint_limits_deg=None,  # the URDF's asymmetric limits
    period_bounds=(25.0 * PANDA_T_FINAL, 250.0 * PANDA_T_FINAL),  # as the paper's 1e3..1e4 s
)

#: The harder scene: the same motion through a cluster of three spheres.
PANDA_SHELF_SETTINGS = replace(
    PANDA_SETTINGS,
    obstacles=(
        *PANDA_SETTINGS.obstacles,
        Sphere((0.285, 0.374, 0.29), 0.041),
        Sphere((0.393, 0.173, 0.333), 0.078),
    ),
)

SCENES: tuple[Scene, ...] = (
    Scene(
        "paper",
        "Liu et al. (2022) 7-DOF trajectory MOP, calibrated arm ψ0 = 213° (61% collision-free)",
        partial(paper_arm, "paper"),
        PlanningSettings(),
    ),
    Scene(
        "paper-tight",
        "as 'paper' with ψ0 = 210°: the near-straight path collides (33% collision-free)",
        partial(paper_arm, "paper-tight"),
        PlanningSettings(),
    ),
    Scene(
        "panda",
        "Franka Panda (URDF) pick-and-place past a sphere, speed and torque limits (g4, g5)",
        panda_arm,
        PANDA_SETTINGS,
    ),
    Scene(
        "panda-shelf",
        "as 'panda' through three spheres: the straight path collides deeper, fewer paths are free",
        panda_arm,
        PANDA_SHELF_SETTINGS,
    ),
)
