"""The built-in arms: the paper's 7-DOF S-R-S arm (docs/spec.md §9) in its two calibrated variants,
and the Franka Emika Panda read from its published URDF (docs/panda.md).

Fig. 5 of Liu et al. (2022) is lost; the geometry below is the RECONSTRUCTED instance of
docs/spec.md §9 (modified DH, 1.1 m pedestal, 2.20 m and 1.15 m booms, 0.30 m
tool). The masses, centres of mass and inertias are the paper's Table 1, each expressed in its
DH link frame. The two variants differ only in the joint offsets, which set the elbow's swivel
ψ0 at the home pose: ``paper`` (ψ0 = 213°) and ``paper-tight`` (ψ0 = 210°).
"""

from __future__ import annotations

import functools
import importlib.metadata
import math
from pathlib import Path

from .model import Body, Capsule, Joint, Node, NodeSphere, Placement, RobotModel, modified_dh
from .urdf import load_urdf

_DEG = math.pi / 180.0

#: (α_{i-1} deg, a_{i-1} m, d_i m) per joint, docs/spec.md §9.
_DH_ROWS: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 1.10),
    (-90.0, 0.0, 0.0),
    (90.0, 0.0, 0.0),
    (0.0, 2.20, 0.0),
    (0.0, 1.15, 0.0),
    (-90.0, 0.0, 0.0),
    (90.0, 0.0, 0.0),
)

#: Joint offsets (rad) per variant, docs/spec.md §9.
OFFSETS: dict[str, tuple[float, ...]] = {
    "paper": (
        -0.994837673636766,
        -1.603467635944879,
        -0.343444031685713,
        +0.529336518722601,
        -0.185892487036888,
        +1.603467635944879,
        +0.994837673636768,
    ),
    "paper-tight": (
        -1.047197551196597,
        -1.594790133564189,
        -0.344927675147439,
        +0.529336518722601,
        -0.184408843575163,
        +1.594790133564189,
        +1.047197551196597,
    ),
}

#: Paper Table 1: mass (kg), COM in link frame (m), inertia about COM (kg m²).
_BODIES: tuple[Body, ...] = (
    Body(75.0, (0.0, -0.05, 0.0), ((0.0733, 0, 0), (0, 0.0630, 0), (0, 0, 0.0733))),
    Body(75.0, (0.0, 0.05, 0.0), ((0.0733, 0, 0), (0, 0.0360, 0), (0, 0, 0.0733))),
    Body(25.0, (0.55, 0.0, 0.0), ((0.1750, 0, 0), (0, 14.2045, 0), (0, 0, 14.2045))),
    Body(28.0, (0.391, 0.0, -0.054), ((0.143, 0, -0.014), (0, 3.416, 0), (-0.014, 0, 3.416))),
    Body(5.0, (0.0, 0.0, 0.05), ((0.017, 0, 0), (0, 0.017, 0), (0, 0, 0.025))),
    Body(5.0, (0.0, 0.0, 0.05), ((0.017, 0, 0), (0, 0.017, 0), (0, 0, 0.025))),
    Body(5.0, (0.0, 0.0, 0.1), ((0.025, 0, 0), (0, 0.079, 0), (0, 0, 0.079))),
)

#: Joint limits of the paper's task, ±100° on every joint.
JOINT_LIMIT = 100.0 * _DEG
#: Radius of every capsule and joint sphere (m), paper Sect. 6.
LINK_RADIUS = 0.1
TOOL_LENGTH = 0.30


def paper_arm(variant: str = "paper") -> RobotModel:
    """The calibrated arm of docs/spec.md §9; ``variant`` is ``"paper"`` or ``"paper-tight"``."""
    if variant not in OFFSETS:
        raise ValueError(f"unknown arm variant {variant!r}; valid: {sorted(OFFSETS)}")
    joints = tuple(
        Joint(
            name=f"J{i + 1}",
            placement=modified_dh(alpha * _DEG, a, d, offset),
            q_min=-JOINT_LIMIT,
            q_max=JOINT_LIMIT,
        )
        for i, ((alpha, a, d), offset) in enumerate(zip(_DH_ROWS, OFFSETS[variant], strict=True))
    )
    n = len(joints)
    nodes = (
        Node("B", 0),
        Node("S", 1),
        Node("E", 4),
        Node("W", 5),
        Node("T", n + 1),
    )
    capsules = (
        Capsule("pedestal", "B", "S", LINK_RADIUS),
        Capsule("boom1", "S", "E", LINK_RADIUS),
        Capsule("boom2", "E", "W", LINK_RADIUS),
        Capsule("wrist", "W", "T", LINK_RADIUS),
    )
    # Each joint sphere is reported with the link that ends on it (paper Eq. 15: r^j at P_{i+1}).
    spheres = (
        NodeSphere("S", LINK_RADIUS, "pedestal"),
        NodeSphere("E", LINK_RADIUS, "boom1"),
        NodeSphere("W", LINK_RADIUS, "boom2"),
    )
    return RobotModel(
        name=variant,
        joints=joints,
        bodies=_BODIES,
        tool=Placement(translation=(0.0, 0.0, TOOL_LENGTH)),
        nodes=nodes,
        capsules=capsules,
        spheres=spheres,
        description=f"S-R-S 7-DOF arm of docs/spec.md §9, variant {variant!r}",
    )


#: The Franka Emika Panda's description with primitive collision geometry, in example-robot-data.
PANDA_URDF = "robots/panda_description/urdf/panda_collision.urdf"
#: Its end-effector frame (between the closed fingertips) and base link.
PANDA_TIP, PANDA_BASE = "panda_hand_tcp", "panda_link0"


class RobotDataMissing(ValueError):
    """The robot description files are not installed; the message says what to install."""


def example_robot_data_file(relative: str) -> Path:
    """A file of the ``example-robot-data`` distribution (it has no Python locator since 4.4).

    Raises :class:`RobotDataMissing` saying what to install when the package is missing.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise RobotDataMissing(
            "the Panda problems need the robot descriptions of example-robot-data (~430 MB): "
            "pip install 'trajbench[robots]' (or pip install example-robot-data)"
        ) from None
    for entry in dist.files or ():
        if str(entry).endswith(relative):
            return Path(str(dist.locate_file(entry)))
    raise RobotDataMissing(
        f"example-robot-data {dist.version} has no {relative}; reinstall it "
        "(pip install --force-reinstall example-robot-data)"
    )


@functools.cache
def panda_arm() -> RobotModel:
    """The Franka Emika Panda from ``panda_collision.urdf`` of example-robot-data: 7 revolute
    joints from ``panda_link0`` to ``panda_hand_tcp``, fingers locked closed, 13 capsules."""
    return load_urdf(
        example_robot_data_file(PANDA_URDF), PANDA_TIP, base_link=PANDA_BASE, name="panda"
    )
