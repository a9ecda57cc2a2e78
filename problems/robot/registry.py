"""Name → arm registry: the paper's arm and every serial arm of example-robot-data.

An entry says how to build one :class:`~problems.robot.model.RobotModel`: a factory of no
arguments (the paper's arm) or a URDF with its tool link (and base link, locked joints). The
URDF arms are the serial arms of example-robot-data with 6 or 7 revolute or continuous joints
on the chain from the root to the tool and at most two other movable joints (a gripper's,
held closed), each named after its file's stem; ``tests/test_arms.py`` finds them in the
installed package by that rule and checks this table against what it finds, and every arm
against Pinocchio's reading of the same file.

Meshes are covered by fitted capsules (:mod:`problems.robot.capsule_fit`); a file with
primitive collision geometry (``panda_collision``) keeps its capsules. The store is a
:class:`~algorithms.core.registry.Registry`, so plug-ins and tests add and remove arms as they
do problems.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from algorithms.core.registry import BUILTIN, Registry

from .model import RobotModel


@dataclass(frozen=True)
class ArmEntry:
    """A registered arm: ``urdf`` (a path inside example-robot-data's ``robots`` folder, or an
    absolute path) with ``tip`` and ``base`` links and ``locked`` (joint, value) pairs, or a
    ``factory`` of no arguments; ``description`` for listings, ``origin`` as every entry."""

    name: str
    description: str
    urdf: str = ""
    tip: str = ""
    base: str | None = None
    locked: tuple[tuple[str, float], ...] = ()
    factory: Callable[[], RobotModel] | None = None
    origin: str = BUILTIN


#: every arm entry, built-ins and plug-ins
REGISTRY: Registry[ArmEntry] = Registry("arm", ArmEntry)

#: the URDF arms of example-robot-data: name (the file's stem) -> (file, tool link, what it is)
EXAMPLE_ROBOT_DATA_ARMS: dict[str, tuple[str, str, str]] = {
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector",
               "Kinova Jaco 2 (6 joints, continuous ones among them)"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp",
              "Franka Emika Panda with its visual-grade collision meshes"),
    "panda_collision": ("panda_description/urdf/panda_collision.urdf", "panda_hand_tcp",
                        "Franka Emika Panda, capsule collision model (the panda problems')"),
    "so100": ("so_arm_description/urdf/so100.urdf", "jaw", "SO-100 (5 joints and the jaw's)"),
    "so101": ("so_arm_description/urdf/so101.urdf", "moving_jaw_so101_v1_link",
              "SO-101 (5 joints and the jaw's)"),
    "talos_left_arm": ("talos_data/robots/talos_left_arm.urdf", "gripper_left_motor_double_link",
                       "TALOS humanoid's left arm (7 joints)"),
    "ur10_joint_limited_robot": ("ur_description/urdf/ur10_joint_limited_robot.urdf", "ee_link",
                                 "Universal Robots UR10, joints limited to ±π"),
    "ur10_robot": ("ur_description/urdf/ur10_robot.urdf", "ee_link", "Universal Robots UR10"),
    "ur3_gripper": ("ur_description/urdf/ur3_gripper.urdf", "ee_link",
                    "Universal Robots UR3 with a gripper"),
    "ur3_joint_limited_robot": ("ur_description/urdf/ur3_joint_limited_robot.urdf", "ee_link",
                                "Universal Robots UR3, joints limited to ±π"),
    "ur3_robot": ("ur_description/urdf/ur3_robot.urdf", "ee_link", "Universal Robots UR3"),
    "ur5_gripper": ("ur_description/urdf/ur5_gripper.urdf", "ee_link",
                    "Universal Robots UR5 with a gripper"),
    "ur5_joint_limited_robot": ("ur_description/urdf/ur5_joint_limited_robot.urdf", "ee_link",
                                "Universal Robots UR5, joints limited to ±π"),
    "ur5_robot": ("ur_description/urdf/ur5_robot.urdf", "ee_link", "Universal Robots UR5"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "link_eef", "UFACTORY xArm 7 (7 joints)"),
    "z1": ("z1_description/urdf/z1.urdf", "gripperMover", "Unitree Z1 (6 joints and the gripper's)"),
}  # fmt: skip


def _builtins() -> None:
    from .arms import paper_arm

    REGISTRY.add(ArmEntry("paper", "the paper's 7-joint arm (Liu et al. 2022)", factory=paper_arm))
    for name, (urdf, tip, what) in EXAMPLE_ROBOT_DATA_ARMS.items():
        REGISTRY.add(ArmEntry(name, f"{what}, from example-robot-data", urdf=urdf, tip=tip))


REGISTRY.register_later(_builtins)


def names() -> list[str]:
    """The registered arms: the paper's, then the URDF arms, then plug-ins'."""
    return REGISTRY.names()


def describe(name: str) -> ArmEntry:
    """The entry of arm ``name``; ``ValueError`` listing the arms for an unknown one."""
    return REGISTRY.describe(name)


def arm(name: str) -> RobotModel:
    """The arm ``name`` as a RobotModel (built once per process)."""
    return _build(describe(name))


@functools.lru_cache(maxsize=64)
def _build(entry: ArmEntry) -> RobotModel:
    if entry.factory is not None:
        return entry.factory()
    from pathlib import Path

    from .arms import example_robot_data_file
    from .urdf import load_urdf

    path = Path(entry.urdf)
    if not path.is_absolute():
        path = example_robot_data_file(f"robots/{entry.urdf}")
    return load_urdf(
        path, entry.tip, base_link=entry.base, locked=dict(entry.locked), name=entry.name
    )


def summary(name: str) -> dict[str, Any]:
    """What ``bench list`` shows of an arm: joints, capsules, where it came from."""
    robot = arm(name)
    return {
        "name": name,
        "joints": robot.n_joints,
        "capsules": len(robot.capsules),
        "source": robot.source or "built in code",
        "description": describe(name).description,
    }
