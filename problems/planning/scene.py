"""The scene of a trajectory problem as the rollout's graph sees it: obstacles, start and goal
pose, initial joint angles (docs/spec.md §2, §5).

:class:`ObstacleTerms` is one obstacle in the graph: its kind (``"sphere"`` or ``"capsule"``),
its points (3×1 each: the centre, or the axis' start and end, m) and its radius (m), either as
constants of the settings (:func:`constant_obstacles`, the graph of a scene baked into its
source) or as slices of a run-time parameter vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .settings import Box, CapsuleObstacle, PlanningSettings, Sphere
from .step import named_slices

#: The obstacle kinds of a scene, by class.
KINDS: dict[type, str] = {Sphere: "sphere", CapsuleObstacle: "capsule", Box: "box"}


@dataclass(frozen=True)
class ObstacleTerms:
    """One obstacle in the graph: ``kind``, ``points`` (``(center,)`` or ``(start, end)``, each
    a 3×1 SX, m; a box's ``(center, axes, half)``: 3×1, 3×3 with the box's axes as columns,
    3×1 half edge lengths) and ``radius`` (m, a float or a 1×1 SX)."""

    kind: str
    points: tuple[Any, ...]
    radius: Any


def folded_dot(u: ca.SX, v: ca.SX, base: ca.SX) -> ca.SX:
    """u·v (3×1 each) as the graph of a constant scene computes it, where u = z − ``base`` with
    z an obstacle's parameters: if ``base`` is constant (a node fixed to the robot's base), u is
    a constant there, and SX folds a constant c times a product d·x into (c·d)·x when it builds
    the graph; a parameter's product is ordered the same way so the bits agree. Otherwise the
    plain ``ca.dot``."""
    if not base.is_constant():
        return ca.dot(u, v)
    terms = []
    for i in range(u.numel()):
        vi = v[i]
        if vi.is_op(ca.OP_MUL) and vi.dep(0).is_constant():
            terms.append((u[i] * vi.dep(0)) * vi.dep(1))
        elif vi.is_op(ca.OP_MUL) and vi.dep(1).is_constant():
            terms.append((u[i] * vi.dep(1)) * vi.dep(0))
        else:
            terms.append(u[i] * vi)
    total = terms[0]
    for term in terms[1:]:
        total = total + term
    return total


def obstacle_signature(settings: PlanningSettings) -> tuple[str, ...]:
    """The kinds of the obstacles in order, e.g. ``("sphere", "capsule")``."""
    return tuple(KINDS[type(obs)] for obs in settings.obstacles)


def constant_obstacles(settings: PlanningSettings) -> list[ObstacleTerms]:
    """The obstacles of ``settings`` as SX constants (their numbers in the generated source)."""
    out = []
    for obs in settings.obstacles:
        if isinstance(obs, Sphere):
            points: tuple[Any, ...] = (ca.SX(np.asarray(obs.center, dtype=float)),)
        elif isinstance(obs, Box):
            points = (
                ca.SX(np.asarray(obs.center, dtype=float)),
                ca.SX(box_axes(obs)),
                ca.SX(0.5 * np.asarray(obs.size, dtype=float)),
            )
        else:
            points = (
                ca.SX(np.asarray(obs.start, dtype=float)),
                ca.SX(np.asarray(obs.end, dtype=float)),
            )
        out.append(ObstacleTerms(KINDS[type(obs)], points, obs.radius))
    return out


#: Parameter slots of each obstacle kind: a sphere's centre and radius, a capsule's axis start,
#: end and radius (m), a box's centre, axes (column-major), half edge lengths and radius.
_SLOTS: dict[str, int] = {"sphere": 4, "capsule": 7, "box": 16}


def box_axes(box: Box) -> np.ndarray:
    """The box's axes as the columns of a rotation matrix (3×3), from its roll-pitch-yaw."""
    from ..robot.kinematics import rpy_to_matrix

    return np.array(ca.evalf(rpy_to_matrix(ca.DM(np.deg2rad(box.rpy_deg)))), dtype=float)


def fixed_coordinates(settings: PlanningSettings) -> tuple[bool, ...]:
    """Per pose coordinate (x, y, z, α, β, γ): whether the goal equals the start (Δ = 0)."""
    delta = settings.goal_pose - settings.start_pose
    return tuple(bool(d == 0.0) for d in delta)


def fixed_sincos(settings: PlanningSettings, angles: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of the start angles ``angles`` (0 α, 1 β, 2 γ) by the numerics' SX sin/cos,
    the values the constant graph folds (k each)."""
    from ..robot.trig import sincos_for

    rpy = ca.SX(settings.start_pose[3:])
    cos, sin = sincos_for(settings.numerics)(rpy)
    values = np.array(ca.evalf(ca.vertcat(cos, sin)), dtype=float).ravel()
    return values[angles], values[[3 + j for j in angles]]


def goal_rotation(settings: PlanningSettings) -> np.ndarray:
    """R_des (3×3) of the goal's roll-pitch-yaw, by the same SX expression of the numerics'
    sin/cos that a constant scene's graph folds when it is built, so a parameter carrying it
    holds the very bits the constant graph computes with."""
    from ..robot.kinematics import rpy_to_matrix
    from ..robot.trig import sincos_for

    rpy = ca.SX(settings.goal_pose[3:])
    rot = rpy_to_matrix(rpy, *sincos_for(settings.numerics)(rpy))
    return np.array(ca.evalf(rot), dtype=float)


class SceneLayout:
    """The scene of a problem as a run-time parameter vector p (docs/robot-problem.md).

    One layout per *obstacle signature* (the kinds in order) and joint count; its
    :meth:`values` for a scene is ``p`` (``size``,), in this order:

    * per obstacle, a sphere's centre (3) and radius (1), a capsule's start (3), end (3)
      and radius (1), or a box's centre (3), axes (9, column-major), half edge lengths (3)
      and radius (1) (m);
    * ``start`` (6): the start pose [x, y, z (m), α, β, γ (rad)], and ``delta`` (6): goal −
      start, the two numbers the cosine polynomial's target uses;
    * ``goal_position`` (3, m) and ``goal_rotation`` (9: R_des column-major, :func:`goal_rotation`);
    * ``q_init`` (n, rad).

    ``fixed`` (6 flags) marks the pose coordinates that do not move (goal = start). It is part of
    the layout's identity like the obstacle kinds: in such a coordinate the target is the start
    value with zero rate, as the constant graph has it (it folds x_ini + 0·s), and a fixed angle's
    cosine and sine are two more values (``fixed_cos``, ``fixed_sin``, computed once by the
    numerics' SX sin/cos, as the constant graph folds them) instead of a sin/cos per step.

    The first ``fold_size`` values (obstacles, start, delta, the fixed angles' cosines and sines)
    are what one step of the time loop needs: they ride along in the fold's state, like the
    trajectory constants (:class:`~problems.planning.step.StateLayout`).
    """

    def __init__(
        self, signature: tuple[str, ...], n_joints: int, fixed: tuple[bool, ...] = (False,) * 6
    ) -> None:
        unknown = [k for k in signature if k not in _SLOTS]
        if unknown or not signature:
            raise ValueError(
                f"obstacle signature {signature!r} is not allowed; it must be a non-empty tuple "
                f"of {', '.join(map(repr, _SLOTS))}"
            )
        self.signature = signature
        self.n_joints = n_joints
        self.fixed = tuple(bool(f) for f in fixed)
        #: indices (0 α, 1 β, 2 γ) of the fixed angles
        self.fixed_angles = [j for j in range(3) if self.fixed[3 + j]]
        sizes = [(f"obstacle{i}", _SLOTS[kind]) for i, kind in enumerate(signature)]
        sizes += [("start", 6), ("delta", 6)]
        if self.fixed_angles:
            sizes += [("fixed_cos", len(self.fixed_angles)), ("fixed_sin", len(self.fixed_angles))]
        self.fold_size = sum(size for _, size in sizes)
        sizes += [("goal_position", 3), ("goal_rotation", 9), ("q_init", n_joints)]
        self.slices, self.size = named_slices(sizes)

    @classmethod
    def of(cls, settings: PlanningSettings, n_joints: int) -> SceneLayout:
        """The layout of the scene of ``settings`` for an arm of ``n_joints`` joints."""
        return cls(obstacle_signature(settings), n_joints, fixed_coordinates(settings))

    @property
    def key(self) -> tuple[object, ...]:
        """What distinguishes two layouts' graphs: the obstacle kinds, the joints, the fixed
        coordinates."""
        return (self.signature, self.n_joints, self.fixed)

    def values(self, settings: PlanningSettings) -> np.ndarray:
        """p (``size``,) for the scene of ``settings``, whose signature must be this layout's."""
        if SceneLayout.of(settings, len(settings.q_init)).key != self.key:
            raise ValueError(
                f"the scene with obstacles {obstacle_signature(settings)}, "
                f"{len(settings.q_init)} joint angles and fixed coordinates "
                f"{fixed_coordinates(settings)} does not fit the layout {self.signature} with "
                f"{self.n_joints} joints and {self.fixed}; build the layout from these settings"
            )
        parts: list[np.ndarray] = []
        for obs in settings.obstacles:
            if isinstance(obs, Sphere):
                parts += [np.asarray(obs.center, dtype=float), np.array([obs.radius], float)]
            elif isinstance(obs, Box):
                parts += [
                    np.asarray(obs.center, dtype=float),
                    box_axes(obs).ravel(order="F"),
                    0.5 * np.asarray(obs.size, dtype=float),
                    np.array([obs.radius], float),
                ]
            else:
                parts += [
                    np.asarray(obs.start, dtype=float),
                    np.asarray(obs.end, dtype=float),
                    np.array([obs.radius], float),
                ]
        start, goal = settings.start_pose, settings.goal_pose
        parts += [start, goal - start]
        if self.fixed_angles:
            parts += list(fixed_sincos(settings, self.fixed_angles))
        parts += [goal[:3], goal_rotation(settings).ravel(order="F")]
        parts.append(settings.q_init)
        return np.concatenate(parts)

    def split(self, p: Any) -> dict[str, Any]:
        """The named slices of ``p`` (SX, MX or an array)."""
        return {name: p[s] for name, s in self.slices.items()}

    def obstacles(self, fold: Any) -> list[ObstacleTerms]:
        """The obstacles as graph terms, from the first ``fold_size`` values (SX)."""
        out = []
        for i, kind in enumerate(self.signature):
            v = fold[self.slices[f"obstacle{i}"]]
            if kind == "box":
                points: tuple[Any, ...] = (v[0:3], ca.reshape(v[3:12], 3, 3), v[12:15])
            else:
                points = (v[0:3],) if kind == "sphere" else (v[0:3], v[3:6])
            out.append(ObstacleTerms(kind, points, v[-1]))
        return out

    def target_terms(self, fold: Any) -> tuple[Any, Any]:
        """The start pose and goal − start (6×1 each) from the first ``fold_size`` values."""
        return fold[self.slices["start"]], fold[self.slices["delta"]]

    def fixed_sincos(self, fold: Any) -> dict[int, tuple[Any, Any]]:
        """Angle index (0 α, 1 β, 2 γ) → (cos, sin) of each fixed angle, from ``fold``."""
        if not self.fixed_angles:
            return {}
        cos, sin = fold[self.slices["fixed_cos"]], fold[self.slices["fixed_sin"]]
        return {j: (cos[k], sin[k]) for k, j in enumerate(self.fixed_angles)}

    def describe(self) -> str:
        """The layout in words, e.g. ``"obstacles sphere+capsule, fixed α β"``."""
        names = ("x", "y", "z", "α", "β", "γ")
        fixed = " ".join(n for n, f in zip(names, self.fixed, strict=True) if f) or "none"
        return f"obstacles {'+'.join(self.signature)}, fixed {fixed}"
