"""The robot as data: a serial chain of revolute joints, rigid-body inertias and a collision skeleton.

Nothing here is symbolic or numeric code; :mod:`problems.robot.kinematics` and
:mod:`problems.robot.dynamics` turn a :class:`RobotModel` into CasADi functions, and the tests
turn the same object into a Pinocchio model. Another arm (e.g. read from a URDF) only has to
produce a :class:`RobotModel`.

Conventions (units: m, rad, kg, kg m²):

* Frame 0 is the base (= world) frame, z up. Joint ``i`` (1-based) has a constant *placement*
  ``M_i`` (rotation, translation) of its frame relative to frame ``i-1`` at ``q_i = 0`` and
  rotates about ``axis`` given in its own frame:
  ``T_{0,i} = T_{0,i-1} · M_i · Rot(axis_i, q_i)``.
* Link ``i`` is the rigid body attached to frame ``i``; its centre of mass and its inertia tensor
  (about the centre of mass, axes parallel to frame ``i``) are expressed in frame ``i``.
* The tool frame is ``T_{0,E} = T_{0,n} · tool`` (constant).
* Collision nodes are points fixed in a frame (0 = base, 1..n = joint frames, n+1 = tool).
  Capsules join two nodes; node spheres sit on a node. Each sphere belongs to one capsule (the
  link it is reported with).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace

import numpy as np

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]

_IDENTITY: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _snap(value: float) -> float:
    """Round trigonometric noise (cos 90° = 6e-17) to the exact 0 or ±1 it stands for.

    Exact zeros let CasADi drop whole products from the symbolic graph and make the Pinocchio
    oracle see exactly the same numbers.
    """
    for exact in (0.0, 1.0, -1.0):
        if abs(value - exact) < 1e-14:
            return exact
    return value


def _vec3(v: np.ndarray) -> Vec3:
    x, y, z = (_snap(float(c)) for c in v)
    return (x, y, z)


def _mat3(m: np.ndarray) -> Mat3:
    return (_vec3(m[0]), _vec3(m[1]), _vec3(m[2]))


@dataclass(frozen=True)
class Placement:
    """A constant rigid transform: ``p_parent = rotation @ p_child + translation`` (m)."""

    rotation: Mat3 = _IDENTITY
    translation: Vec3 = (0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """Homogeneous 4×4 matrix."""
        out = np.eye(4)
        out[:3, :3] = np.asarray(self.rotation)
        out[:3, 3] = np.asarray(self.translation)
        return out


@dataclass(frozen=True)
class Joint:
    """A revolute joint: placement of its frame in the parent frame, axis, position limits
    (rad) and actuator limits: speed ``velocity_max`` (rad/s) and torque ``effort_max`` (N·m),
    ``inf`` when the arm's data gives none."""

    name: str
    placement: Placement
    axis: Vec3 = (0.0, 0.0, 1.0)
    q_min: float = -math.pi
    q_max: float = math.pi
    velocity_max: float = math.inf
    effort_max: float = math.inf


@dataclass(frozen=True)
class Body:
    """Rigid link attached to a joint frame: mass (kg), COM (m) and inertia about the COM (kg m²)."""

    mass: float
    com: Vec3
    inertia: Mat3


@dataclass(frozen=True)
class Node:
    """A collision node: point ``offset`` (m) fixed in frame ``frame`` (0 base … n+1 tool)."""

    name: str
    frame: int
    offset: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Capsule:
    """Segment between two nodes swept by a sphere of ``radius`` (m). With ``start == end`` the
    segment is a point and the capsule a sphere (a URDF's lone collision sphere)."""

    name: str
    start: str
    end: str
    radius: float


@dataclass(frozen=True)
class NodeSphere:
    """Sphere of ``radius`` (m) centred on ``node``, reported with capsule ``link``."""

    node: str
    radius: float
    link: str


@dataclass(frozen=True)
class RobotModel:
    """A serial arm with revolute joints, as data. See the module docstring for conventions."""

    name: str
    joints: tuple[Joint, ...]
    bodies: tuple[Body, ...]
    tool: Placement
    nodes: tuple[Node, ...]
    capsules: tuple[Capsule, ...]
    spheres: tuple[NodeSphere, ...] = ()
    gravity: Vec3 = (0.0, 0.0, -9.81)
    description: str = field(default="", compare=False)
    #: Where the data came from when it was read from a file (``"<name> sha256:<hex>"``), so
    #: a changed description file changes a problem's identity; empty for arms defined in code.
    source: str = ""

    def __post_init__(self) -> None:
        n = len(self.joints)
        if len(self.bodies) != n:
            raise ValueError(
                f"{self.name}: {n} joints but {len(self.bodies)} bodies; need one each"
            )
        names = [node.name for node in self.nodes]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: duplicate node names in {names}")
        for node in self.nodes:
            if not 0 <= node.frame <= n + 1:
                raise ValueError(
                    f"{self.name}: node {node.name!r} is on frame {node.frame}; "
                    f"frames are 0 (base) .. {n} (joints) and {n + 1} (tool)"
                )
        links = [c.name for c in self.capsules]
        for cap in self.capsules:
            for end in (cap.start, cap.end):
                if end not in names:
                    raise ValueError(f"{self.name}: capsule {cap.name!r} uses unknown node {end!r}")
        for sph in self.spheres:
            if sph.node not in names:
                raise ValueError(f"{self.name}: sphere on unknown node {sph.node!r}")
            if sph.link not in links:
                raise ValueError(f"{self.name}: sphere reported with unknown link {sph.link!r}")
        for joint in self.joints:
            if not joint.q_min < joint.q_max:
                raise ValueError(
                    f"{self.name}: joint {joint.name!r} has q_min={joint.q_min} >= "
                    f"q_max={joint.q_max}"
                )
            for limit in ("velocity_max", "effort_max"):
                if not getattr(joint, limit) > 0:
                    raise ValueError(
                        f"{self.name}: joint {joint.name!r} has {limit}={getattr(joint, limit)!r}; "
                        "it must be > 0 (math.inf for none)"
                    )

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def q_min(self) -> np.ndarray:
        """Lower joint limits, shape (n,), rad."""
        return np.array([j.q_min for j in self.joints])

    @property
    def q_max(self) -> np.ndarray:
        """Upper joint limits, shape (n,), rad."""
        return np.array([j.q_max for j in self.joints])

    @property
    def velocity_max(self) -> np.ndarray:
        """Joint speed limits, shape (n,), rad/s (``inf``: none)."""
        return np.array([j.velocity_max for j in self.joints])

    @property
    def effort_max(self) -> np.ndarray:
        """Joint torque limits, shape (n,), N·m (``inf``: none)."""
        return np.array([j.effort_max for j in self.joints])

    @property
    def has_actuator_limits(self) -> bool:
        """Whether any joint has a finite speed or torque limit: then the planning problem gets
        the constraints g4 (speed) and g5 (torque)."""
        return bool(np.isfinite(self.velocity_max).any() or np.isfinite(self.effort_max).any())

    @property
    def link_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.capsules)

    def node(self, name: str) -> Node:
        for node in self.nodes:
            if node.name == name:
                return node
        raise KeyError(name)

    def digest(self) -> str:
        """SHA-256 (hex) of the model's data, its free-text ``description`` left out: equal for
        two models that give the same graphs, in any process (``repr`` of frozen dataclasses of
        tuples, strings and floats, which round-trip exactly)."""
        return hashlib.sha256(repr(replace(self, description="")).encode()).hexdigest()

    def with_limits(self, q_min: np.ndarray, q_max: np.ndarray) -> RobotModel:
        """A copy with other joint limits (rad), shape (n,) each."""
        joints = tuple(
            replace(j, q_min=float(lo), q_max=float(hi))
            for j, lo, hi in zip(self.joints, q_min, q_max, strict=True)
        )
        return replace(self, joints=joints)


def modified_dh(alpha: float, a: float, d: float, offset: float) -> Placement:
    """Placement of a modified (Craig) DH joint frame, with ``θ = q + offset``.

    ``T = RotX(α) · TransX(a) · RotZ(θ) · TransZ(d)``. RotZ and TransZ commute, so the constant
    part is ``RotX(α) · TransX(a) · TransZ(d) · RotZ(offset)`` and the joint turns about its z.
    """
    ca_, sa = math.cos(alpha), math.sin(alpha)
    co, so = math.cos(offset), math.sin(offset)
    rot_x = np.array([[1, 0, 0], [0, ca_, -sa], [0, sa, ca_]])
    rot_z = np.array([[co, -so, 0], [so, co, 0], [0, 0, 1]])
    rotation = rot_x @ rot_z
    translation = np.array([a, 0.0, 0.0]) + rot_x @ np.array([0.0, 0.0, d])
    return Placement(_mat3(rotation), _vec3(translation))
