"""Configuration of the trajectory-planning problem, as validated frozen data.

Every RECONSTRUCTED choice of docs/spec.md is a named field here, with the spec's
value as its default, so a user who has the original paper's details can swap it.
Units: m, rad, s — except fields whose name ends in ``_deg``, which are degrees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Sphere:
    """A spherical obstacle: centre (m, base frame) and radius (m)."""

    center: Vec3
    radius: float


#: The numerics versions of the rollout (``PlanningSettings.numerics``) and what they compute.
NUMERICS_VERSIONS: dict[int, str] = {
    1: "libm sin/cos, as evaluated before December 2026",
    2: "in-graph polynomial sin/cos, machine-independent",
}

#: The paper's obstacle (Sect. 6).
PAPER_OBSTACLE = Sphere((-0.5, 0.3, 1.25), 0.2)


@dataclass(frozen=True)
class PlanningSettings:
    """Everything that defines one trajectory-planning instance besides the robot.

    Attributes
    ----------
    n_steps:
        Number N of explicit-Euler steps of the IK ODE over ``[0, t_final]``; the grid has N + 1
        samples. Default 400 (dt = 0.1 s), justified by the convergence study in
        docs/measurements.md ("Grid convergence").
    t_final:
        Motion time t_f (s), paper: 40.
    kp:
        Closed-loop IK gain K_p (1/s) on the pose error, docs/spec.md §9: 3.
    damping:
        Damping λ of the pseudo-inverse Jᵀ(JJᵀ + λ²I)⁻¹ (dimensionless on the Jacobian's scale,
        docs/spec.md §9: 1e-3).
    k_null:
        Gain k of the null-space term k(I − J⁺J)∇H; negative descends H, i.e. *avoids* the joint
        limits (docs/spec.md §4: −0.1).
    obstacles:
        Spherical obstacles; the clearance is the minimum over all of them.
    start_position, start_rpy_deg:
        End-effector pose at t = 0 (m; roll-pitch-yaw in degrees, R = Rz(γ)Ry(β)Rx(α)). Must equal
        FK(q_init); the problem checks it to 1e-6.
    goal_position, goal_rpy_deg:
        Desired end-effector pose at t_f.
    q_init_deg:
        Initial joint angles (deg), paper: all zero.
    joint_limits_deg:
        (q_min, q_max) applied to every joint (deg), paper: ±100; ``None`` keeps the robot's.
    penalty_scale_clear, penalty_collision:
        λ1 and λ2 of Eq. 16: obt = −λ1·d_min if d_min > 0, else λ2.
    tol_position, tol_orientation_deg:
        Final-pose tolerances of g3 (m, deg).
    denominator_eps:
        ε guarding the cosine polynomial's denominator cos(2πt_f/T + φ) − cos φ: a value with
        |den| < ε is replaced by ±ε (its sign, + for 0). The path is then far off the segment and
        the constraints judge it (docs/spec.md §3).
    orientation_error:
        Rotation error e_R of the closed-loop IK: ``"vee"`` = ½ vee(R_d Rᵀ − R R_dᵀ) (the spec's
        calibration) or ``"rotvec"`` = the rotation vector of R_d Rᵀ.
    limit_margin:
        Fraction of each joint's range kept away from the limits when ∇H is evaluated: q is
        clipped to [q_min + m·range, q_max − m·range] so the gradient keeps its sign outside.
    period_bounds, phase_bounds:
        Bounds of the periods T_j (s) and phases φ_j (rad) of the decision vector.
    numerics:
        Version of the floating-point recipe of the rollout (:data:`NUMERICS_VERSIONS`).
        1 = the C library's sin/cos, as the rollouts were evaluated before December 2026: the
        last bits depend on the machine's libm and on the evaluation path. 2 (default) = sin/cos
        as an in-graph polynomial of basic IEEE operations (:mod:`problems.robot.trig`), so the
        CasADi VM, the compiled C code and SIMD code give the same bits on every machine. The two
        versions agree to about 1e-12 relative on a typical rollout (more where the IK is
        ill-conditioned; one whose joint angles blow up can end anywhere), never bit for bit: keep
        1 to reproduce old stored runs. Being a settings field, it is part of a robot problem's
        configuration and so of its run keys.
    """

    n_steps: int = 400
    t_final: float = 40.0
    kp: float = 3.0
    damping: float = 1e-3
    k_null: float = -0.1
    obstacles: tuple[Sphere, ...] = (PAPER_OBSTACLE,)
    start_position: Vec3 = (-0.5, -0.2, 4.6)
    start_rpy_deg: Vec3 = (0.0, 0.0, 0.0)
    goal_position: Vec3 = (-1.50, 1.20, 3.60)
    goal_rpy_deg: Vec3 = (78.0, -73.0, -90.0)
    q_init_deg: tuple[float, ...] = (0.0,) * 7
    joint_limits_deg: tuple[float, float] | None = (-100.0, 100.0)
    penalty_scale_clear: float = 0.01
    penalty_collision: float = 10.0
    tol_position: float = 1e-3
    tol_orientation_deg: float = 0.1
    denominator_eps: float = 1e-9
    limit_margin: float = 1e-6
    orientation_error: str = "vee"
    period_bounds: tuple[float, float] = (1e3, 1e4)
    phase_bounds: tuple[float, float] = (-math.pi, math.pi)
    numerics: int = 2

    def __post_init__(self) -> None:
        _check_int(self, "n_steps", 4, 1_000_000)
        if (
            isinstance(self.numerics, bool)
            or not isinstance(self.numerics, int | np.integer)
            or self.numerics not in NUMERICS_VERSIONS
        ):
            versions = "; ".join(f"{k} = {v}" for k, v in NUMERICS_VERSIONS.items())
            raise ValueError(
                f"numerics={self.numerics!r} is not allowed; use one of "
                f"{{{', '.join(map(str, NUMERICS_VERSIONS))}}} ({versions})"
            )
        for name, lo in (("t_final", 0.0), ("kp", -1e-300), ("damping", 0.0)):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > lo):
                raise ValueError(
                    f"{name}={value!r} is not allowed; it must be a finite number > {lo:g}"
                )
        for name in ("k_null", "penalty_scale_clear", "penalty_collision", "denominator_eps"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name}={getattr(self, name)!r} must be finite")
        if self.denominator_eps <= 0:
            raise ValueError(f"denominator_eps={self.denominator_eps!r} must be > 0 (e.g. 1e-9)")
        if self.orientation_error not in ("vee", "rotvec"):
            raise ValueError(
                f"orientation_error={self.orientation_error!r} is not allowed; use 'vee' or 'rotvec'"
            )
        if not 0 <= self.limit_margin < 0.5:
            raise ValueError(f"limit_margin={self.limit_margin!r} must lie in [0, 0.5)")
        for name in ("tol_position", "tol_orientation_deg"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}={getattr(self, name)!r} must be > 0")
        if not self.obstacles:
            raise ValueError("obstacles=() is not allowed: give at least one Sphere")
        for i, obs in enumerate(self.obstacles):
            if not isinstance(obs, Sphere):
                raise ValueError(
                    f"obstacles[{i}]={obs!r} is not a Sphere; use Sphere(center=(x, y, z), radius=r)"
                )
            if len(obs.center) != 3 or not all(math.isfinite(c) for c in obs.center):
                raise ValueError(
                    f"obstacles[{i}].center={obs.center!r} must be 3 finite numbers (m)"
                )
            if not obs.radius >= 0:
                raise ValueError(f"obstacles[{i}].radius={obs.radius!r} must be >= 0 (m)")
        for name in ("start_position", "start_rpy_deg", "goal_position", "goal_rpy_deg"):
            value = getattr(self, name)
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise ValueError(f"{name}={value!r} must be 3 finite numbers")
        if self.joint_limits_deg is not None:
            lo, hi = self.joint_limits_deg
            if not lo < hi:
                raise ValueError(f"joint_limits_deg={self.joint_limits_deg!r} needs q_min < q_max")
        for name in ("period_bounds", "phase_bounds"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"{name}={(lo, hi)!r} needs lower < upper")
        if self.period_bounds[0] <= 0:
            raise ValueError(f"period_bounds={self.period_bounds!r}: periods must be > 0 s")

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


def _check_int(obj: object, name: str, lo: int, hi: int) -> None:
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or not lo <= value <= hi:
        raise ValueError(f"{name}={value!r} is not allowed; it must be an integer in [{lo}, {hi}]")
