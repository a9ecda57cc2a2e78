"""Configuration of the trajectory-planning problem, as validated frozen data.

Every RECONSTRUCTED choice of docs/spec.md is a named field here, with the spec's
value as its default, so a user who has the original paper's details can swap it.
Units: m, rad, s — except fields whose name ends in ``_deg``, which are degrees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from algorithms.core.options import check, document

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Sphere:
    """A spherical obstacle: centre (m, base frame) and radius (m)."""

    center: Vec3
    radius: float


@dataclass(frozen=True)
class CapsuleObstacle:
    """A capsule obstacle: the points within ``radius`` (m) of the segment ``start``–``end``
    (m, base frame), e.g. a pole, a shelf edge or a table edge. ``start == end`` is a sphere.
    (The robot's links are capsules too: :class:`problems.robot.model.Capsule`.)"""

    start: Vec3
    end: Vec3
    radius: float


@dataclass(frozen=True)
class Box:
    """A box obstacle, e.g. a table top, a wall or a shelf board: centre (m, base frame), edge
    lengths ``size`` (m, along the box's own axes), orientation ``rpy_deg`` (deg, roll-pitch-yaw,
    R = Rz(γ)Ry(β)Rx(α), the box's axes in the base frame) and ``radius`` (m), which rounds it:
    the obstacle is every point within ``radius`` of the box."""

    center: Vec3
    size: Vec3
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)
    radius: float = 0.0


#: The obstacle primitives a scene is made of.
Obstacle = Sphere | CapsuleObstacle | Box

#: The numerics versions of the rollout (``PlanningSettings.numerics``) and what they compute.
NUMERICS_VERSIONS: dict[int, str] = {
    1: "libm sin/cos, as evaluated before December 2026",
    2: "in-graph polynomial sin/cos, machine-independent",
}

#: The paper's obstacle (Sect. 6).
PAPER_OBSTACLE = Sphere((-0.5, 0.3, 1.25), 0.2)


@document
@dataclass(frozen=True)
class PlanningSettings:
    """Everything that defines one trajectory-planning instance besides the robot, each option
    declared once with its rule and help (:mod:`algorithms.core.options`); invalid values raise
    ``ValueError`` naming the value, the allowed form and the remedy. Units: m, rad, s, except
    options whose name ends in ``_deg`` (degrees)."""

    n_steps: int = field(
        default=400,
        metadata={
            "help": "number N of explicit-Euler steps of the IK ODE over [0, t_final]; the grid "
            "has N + 1 samples (400: dt = 0.1 s, justified by the convergence study in "
            'docs/measurements.md, "Grid convergence")',
            "int": (4, 1_000_000),
        },
    )
    t_final: float = field(
        default=40.0,
        metadata={"help": "motion time t_f (s), paper: 40", "above": 0.0},
    )
    kp: float = field(
        default=3.0,
        metadata={
            "help": "closed-loop IK gain K_p on the pose error (1/s), docs/spec.md §9: 3",
            "number": (0.0, None),
        },
    )
    damping: float = field(
        default=1e-3,
        metadata={
            "help": "damping λ of the pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹ (dimensionless, on the "
            "Jacobian's scale), docs/spec.md §9: 1e-3",
            "above": 0.0,
        },
    )
    k_null: float = field(
        default=-0.1,
        metadata={
            "help": "gain k of the null-space term k(I − J⁺J)∇H (1/s); negative descends H, "
            "i.e. avoids the joint limits (docs/spec.md §4: −0.1)",
            "number": (None, None),
        },
    )
    obstacles: tuple[Sphere | CapsuleObstacle | Box, ...] = field(
        default=(PAPER_OBSTACLE,),
        metadata={
            "help": "obstacles, at least one: spheres (centre and radius), capsules (segment "
            "start, end and radius) and boxes (centre, edge lengths, roll-pitch-yaw in deg), m, "
            "base frame; the clearance is the minimum over all of them"
        },
    )
    start_position: Vec3 = field(
        default=(-0.5, -0.2, 4.6),
        metadata={
            "help": "end-effector position at t = 0 (m); with start_rpy_deg it must equal "
            "FK(q_init), which the problem checks to 1e-6"
        },
    )
    start_rpy_deg: Vec3 = field(
        default=(0.0, 0.0, 0.0),
        metadata={
            "help": "end-effector roll-pitch-yaw at t = 0 (deg), R = Rz(γ)Ry(β)Rx(α)",
        },
    )
    goal_position: Vec3 = field(
        default=(-1.50, 1.20, 3.60),
        metadata={"help": "desired end-effector position at t_f (m)"},
    )
    goal_rpy_deg: Vec3 = field(
        default=(78.0, -73.0, -90.0),
        metadata={"help": "desired end-effector roll-pitch-yaw at t_f (deg)"},
    )
    q_init_deg: tuple[float, ...] = field(
        default=(0.0,) * 7,
        metadata={"help": "initial joint angles (deg), one per joint, paper: all zero"},
    )
    joint_limits_deg: tuple[float, float] | None = field(
        default=(-100.0, 100.0),
        metadata={
            "help": "(q_min, q_max) applied to every joint (deg), paper: ±100; None keeps the "
            "robot's own limits"
        },
    )
    penalty_scale_clear: float = field(
        default=0.01,
        metadata={
            "help": "λ1 of Eq. 16 (1/s per m): obt = −λ1·d_min if d_min > 0, else λ2",
            "number": (None, None),
        },
    )
    penalty_collision: float = field(
        default=10.0,
        metadata={
            "help": "λ2 of Eq. 16 (rad/s): the obstacle term of a collision",
            "number": (None, None),
        },
    )
    tol_position: float = field(
        default=1e-3,
        metadata={"help": "final-position tolerance of g3 (m)", "above": 0.0},
    )
    tol_orientation_deg: float = field(
        default=0.1,
        metadata={"help": "final-orientation tolerance of g3 (deg)", "above": 0.0},
    )
    denominator_eps: float = field(
        default=1e-9,
        metadata={
            "help": "ε guarding the cosine polynomial's denominator cos(2πt_f/T + φ) − cos φ: a "
            "value with |den| < ε is replaced by ±ε (its sign, + for 0); the path is then far off "
            "the segment and the constraints judge it (docs/spec.md §3)",
            "above": 0.0,
            "remedy": "e.g. 1e-9",
        },
    )
    limit_margin: float = field(
        default=1e-6,
        metadata={
            "help": "fraction m of each joint's range kept away from the limits when ∇H is "
            "evaluated: q is clipped to [q_min + m·range, q_max − m·range] so the gradient keeps "
            "its sign outside; below 0.5",
            "number": (0.0, None),
        },
    )
    orientation_error: str = field(
        default="vee",
        metadata={
            "help": "rotation error e_R of the closed-loop IK: 'vee' = ½ vee(R_d Rᵀ − R R_dᵀ) (the "
            "spec's calibration) or 'rotvec' = the rotation vector of R_d Rᵀ",
            "choices": ("vee", "rotvec"),
        },
    )
    period_bounds: tuple[float, float] = field(
        default=(1e3, 1e4),
        metadata={
            "help": "(lower, upper) bounds of the periods T_j of the decision vector (s), "
            "0 < lower < upper"
        },
    )
    phase_bounds: tuple[float, float] = field(
        default=(-math.pi, math.pi),
        metadata={
            "help": "(lower, upper) bounds of the phases φ_j of the decision vector (rad), "
            "lower < upper"
        },
    )
    numerics: int = field(
        default=2,
        metadata={
            "help": "version of the floating-point recipe of the rollout (NUMERICS_VERSIONS). "
            "1 = the C library's sin/cos, as the rollouts were evaluated before December 2026: "
            "the last bits depend on the machine's libm and on the evaluation path. 2 = sin/cos "
            "as an in-graph polynomial of basic IEEE operations (problems.robot.trig), so the "
            "CasADi VM, the compiled C code and SIMD code give the same bits on every machine. "
            "The two agree to about 1e-12 relative on a typical rollout (more where the IK is "
            "ill-conditioned), never bit for bit: keep 1 to reproduce old stored runs. Part of a "
            "robot problem's configuration and so of its run keys",
            "choices": tuple(NUMERICS_VERSIONS),
            "remedy": "the versions are {"
            + ", ".join(map(str, NUMERICS_VERSIONS))
            + "} ("
            + "; ".join(f"{k} = {v}" for k, v in NUMERICS_VERSIONS.items())
            + ")",
        },
    )

    def __post_init__(self) -> None:
        check(self)
        _check_structure(self)

    # --- derived quantities -------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Step of the time grid (s)."""
        return self.t_final / self.n_steps

    @property
    def times(self) -> np.ndarray:
        """The grid t_n = n·dt, shape (N + 1,), s."""
        return np.linspace(0.0, self.t_final, self.n_steps + 1)

    @property
    def start_pose(self) -> np.ndarray:
        """[x, y, z (m), α, β, γ (rad)], shape (6,)."""
        return np.r_[self.start_position, np.deg2rad(self.start_rpy_deg)]

    @property
    def goal_pose(self) -> np.ndarray:
        """[x, y, z (m), α, β, γ (rad)], shape (6,)."""
        return np.r_[self.goal_position, np.deg2rad(self.goal_rpy_deg)]

    @property
    def q_init(self) -> np.ndarray:
        return np.deg2rad(np.asarray(self.q_init_deg, dtype=float))

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _check_structure(s: PlanningSettings) -> None:
    """The options whose allowed form is a structure, not a declared rule: obstacles, poses,
    limits and bounds."""
    if not s.obstacles:
        raise ValueError(
            "obstacles=() is not allowed; give at least one Sphere(center=(x, y, z), radius=r) "
            "or CapsuleObstacle(start, end, radius) in metres (a sphere far away from the arm "
            "if the task has none)"
        )
    for i, obs in enumerate(s.obstacles):
        if isinstance(obs, Sphere):
            points = {"center": obs.center}
        elif isinstance(obs, CapsuleObstacle):
            points = {"start": obs.start, "end": obs.end}
        elif isinstance(obs, Box):
            points = {"center": obs.center, "rpy_deg": obs.rpy_deg}
            if not (_finite_numbers(obs.size, 3) and all(v > 0 for v in obs.size)):
                raise ValueError(
                    f"obstacles[{i}].size={obs.size!r} is not allowed; it must be 3 finite edge "
                    "lengths > 0 (m)"
                )
        else:
            raise ValueError(
                f"obstacles[{i}]={obs!r} is not a Sphere, a CapsuleObstacle or a Box; use "
                "Sphere(center=(x, y, z), radius=r), CapsuleObstacle(start=(x, y, z), "
                "end=(x, y, z), radius=r) or Box(center=(x, y, z), size=(lx, ly, lz)) in metres"
            )
        for attr, point in points.items():
            if not _finite_numbers(point, 3):
                raise ValueError(
                    f"obstacles[{i}].{attr}={point!r} is not allowed; it must be 3 finite "
                    "numbers (x, y, z) in metres"
                )
        if not (
            isinstance(obs.radius, int | float) and math.isfinite(obs.radius) and obs.radius >= 0
        ):
            raise ValueError(
                f"obstacles[{i}].radius={obs.radius!r} is not allowed; it must be a finite "
                "number >= 0 (m)"
            )
    for name in ("start_position", "start_rpy_deg", "goal_position", "goal_rpy_deg"):
        value = getattr(s, name)
        if not _finite_numbers(value, 3):
            unit = "deg, roll-pitch-yaw" if name.endswith("_deg") else "m, x-y-z"
            raise ValueError(
                f"{name}={value!r} is not allowed; it must be 3 finite numbers ({unit})"
            )
    if not s.limit_margin < 0.5:
        raise ValueError(
            f"limit_margin={s.limit_margin!r} is out of range; it must be a finite number >= 0 "
            "and < 0.5 (a fraction of each joint's range kept from either limit)"
        )
    if s.joint_limits_deg is not None:
        lo, hi = s.joint_limits_deg
        if not lo < hi:
            raise ValueError(
                f"joint_limits_deg={s.joint_limits_deg!r} is not allowed; it must be "
                "(q_min, q_max) in degrees with q_min < q_max, or None for the robot's limits"
            )
    for name, unit in (("period_bounds", "s"), ("phase_bounds", "rad")):
        lo, hi = getattr(s, name)
        if not lo < hi:
            raise ValueError(
                f"{name}={(lo, hi)!r} is not allowed; it must be (lower, upper) in {unit} with "
                "lower < upper"
            )
    if s.period_bounds[0] <= 0:
        raise ValueError(
            f"period_bounds={s.period_bounds!r} is not allowed; periods must be > 0 s "
            "(the paper's are (1e3, 1e4))"
        )


def _finite_numbers(value: tuple[float, ...], n: int) -> bool:
    return len(value) == n and all(math.isfinite(v) for v in value)
