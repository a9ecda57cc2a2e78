"""The rollout of one decision vector as CasADi graphs: trajectory → IK → clearance → costs.

Layout of the computation (docs/spec.md §3–§6), with N = ``settings.n_steps`` and grid t_n = n·dt:

1. ``trajectory_constants`` (per rollout, SX): ω_j = 2π/T_j, φ_j, cos φ_j, the guarded
   reciprocal of the cosine polynomial's denominator and the per-step rotation (cos ω dt,
   sin ω dt) that advances the phase angles exactly, for the six pose coordinates.
2. ``ik_point`` (per grid point, SX): target pose and rate at t_m, tool pose and 6×7 Jacobian at
   q_m, closed-loop damped-least-squares IK with the null-space joint-limit term giving q̇_m,
   and the clearance of every link at q_m.
3. ``sample_costs`` (per grid point, SX): Σ|q̇|, Σ|q⃛|, Σ(q̇_i τ_i)² with τ by RNEA, and the
   joint-limit excursion, from q, q̇, q̈, q⃛ of one sample.
4. ``fold_body`` (per step, SX): ``ik_point`` at q_m, then ``sample_costs`` of sample m − 1 with
   central differences q̈ = (q̇_m − q̇_{m−2})/2dt, q⃛ = (q̇_m − 2q̇_{m−1} + q̇_{m−2})/dt², running
   sums, minimum clearance and maximum excursion, and the explicit-Euler step
   q_{m+1} = q_m + dt·q̇_m. The time loop is a CasADi ``fold`` over m = 2..N (never unrolled).
   Samples 0 and N use the second-order one-sided stencils q̈ = ±(−3q̇_0 + 4q̇_1 − q̇_2)/2dt,
   q⃛ = (2q̇_0 − 5q̇_1 + 4q̇_2 − q̇_3)/dt² (indices counted inward) in a short prologue and
   epilogue; the spec's calibration used central differences inside and did not state its ends.

Every cosine and sine in the graph (joint angles, commanded roll-pitch-yaw, the phase
constants, the final pose) comes from ``sincos_for(settings.numerics)`` and every atan2 (the
final orientation error; with ``orientation_error="rotvec"`` one per IK step) from
``ATAN2_BY_NUMERICS``: libm's for version 1, the in-graph polynomials of
:mod:`problems.robot.trig` for version 2, so that with version 2 the F and G of every
evaluation path (VM, scalar C, SIMD) consist of IEEE basic operations only and are the same
bits on every machine. Only the trace outputs' roll-pitch-yaw (plots) still call libm's atan2.

Objectives (minimised) and constraints (G ≤ 0 feasible), docs/spec.md §6:

* f1 = mean_n Σ_i |q̇_i| + obt, obt = −λ1·d_min if d_min > 0 else λ2 (rad/s)
* f2 = mean_n Σ_i |q⃛_i| (rad/s³)
* f3 = Σ_i ∫ (q̇_i τ_i)² dt, trapezoidal rule (W² s)
* g1 = −d_min (m)
* g2 = max_{n,i} distance of q_i outside [q_min, q_max] (rad)
* g3 = max(‖p(t_f) − p_des‖ − tol_p, (tol_p/tol_θ)·(θ_err − tol_θ)) (m): both the position and
  the orientation error at t_f within tolerance; the orientation term is scaled to metres so
  the two reach 0 together. θ_err is the angle of R_des·R(t_f)ᵀ.

A robot with actuator limits (:attr:`~problems.robot.model.RobotModel.has_actuator_limits`,
e.g. one read from a URDF) adds two real-robot constraints, on every grid sample n:

* g4 = max_{n,i} |q̇_i| / q̇max_i − 1 (dimensionless): the joint speeds within their limits
* g5 = max_{n,i} |τ_i| / τmax_i − 1 (dimensionless): the RNEA torques within their limits

Joints without a limit (``inf``) are left out of the maxima; :func:`constraint_names` gives
the constraints of a robot in order.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..robot.dynamics import inverse_dynamics_rotations
from ..robot.kinematics import (
    chain_frames,
    forward_kinematics,
    geometric_jacobian,
    local_rotations,
    matrix_to_rpy,
    node_positions,
    rpy_rate_matrix,
    rpy_to_matrix,
)
from ..robot.model import RobotModel
from ..robot.trig import ATAN2_BY_NUMERICS, Atan2, sincos_for
from .settings import PlanningSettings

N_VAR = 12
N_OBJ = 3
#: The paper's constraints g1–g3; :func:`constraint_names` adds g4, g5 for actuator limits.
CONSTRAINTS = (
    "g1: collision, −d_min (m)",
    "g2: joint-limit excursion (rad)",
    "g3: final-pose error beyond tolerance (m)",
)
ACTUATOR_CONSTRAINTS = (
    "g4: joint speed, max |q̇|/q̇max − 1",
    "g5: joint torque, max |τ|/τmax − 1",
)


def constraint_names(model: RobotModel) -> tuple[str, ...]:
    """Labels of the constraints a rollout of ``model`` returns, in the order of G."""
    return CONSTRAINTS + (ACTUATOR_CONSTRAINTS if model.has_actuator_limits else ())


#: Names of the trace outputs of :func:`build_rollout` with ``trace=True``, after F and G.
TRACE_OUTPUTS = (
    "q",
    "qd",
    "qdd",
    "qddd",
    "tau",
    "ee_position",
    "ee_rpy",
    "target_position",
    "target_rpy",
    "link_clearance",
)


def spd_solve(a: ca.SX, b: ca.SX) -> ca.SX:
    """Solve ``a x = b`` for symmetric positive definite ``a`` (n×n SX) by LDLᵀ, unrolled.

    Cheaper than a symbolic QR and never forms an inverse; ``a = JJᵀ + λ²I`` is SPD for λ > 0.
    """
    n = a.shape[0]
    lower: list[list[ca.SX]] = [[ca.SX(0)] * n for _ in range(n)]
    diag: list[ca.SX] = [ca.SX(0)] * n
    inv_diag: list[ca.SX] = [ca.SX(0)] * n
    for j in range(n):
        diag[j] = a[j, j] - sum((lower[j][k] ** 2 * diag[k] for k in range(j)), ca.SX(0))
        inv_diag[j] = 1 / diag[j]
        for i in range(j + 1, n):
            acc = a[i, j] - sum((lower[i][k] * lower[j][k] * diag[k] for k in range(j)), ca.SX(0))
            lower[i][j] = acc * inv_diag[j]
    z: list[ca.SX] = []
    for i in range(n):
        z.append(b[i] - sum((lower[i][k] * z[k] for k in range(i)), ca.SX(0)))
    x: list[ca.SX] = [ca.SX(0)] * n
    for i in reversed(range(n)):
        x[i] = z[i] * inv_diag[i] - sum((lower[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
    return ca.vertcat(*x)


def _trajectory_constants(settings: PlanningSettings, xi: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Per-rollout constants of the six cosine polynomials.

    Returns ``consts`` (5×6: cos(ω·dt), sin(ω·dt), ω, cos φ, 1/den) and the initial phase state
    (12×1: cos θ_j(0), sin θ_j(0)), with ω_j = 2π/T_j and den = cos(ω t_f + φ) − cos φ
    guarded by ±ε.
    """
    sincos = sincos_for(settings.numerics)
    period, phase = xi[0:6], xi[6:12]
    omega = 2 * np.pi / period
    cos_phase, sin_phase = sincos(phase)
    cos_final, _ = sincos(omega * settings.t_final + phase)
    den = cos_final - cos_phase
    eps = settings.denominator_eps
    guarded = ca.if_else(ca.fabs(den) < eps, ca.if_else(den >= 0, eps, -eps), den)
    cos_step, sin_step = sincos(omega * settings.dt)
    consts = ca.horzcat(cos_step, sin_step, omega, cos_phase, 1 / guarded).T
    return consts, ca.vertcat(cos_phase, sin_phase)


def _target(
    settings: PlanningSettings, consts: ca.SX, cos_theta: ca.SX, sin_theta: ca.SX
) -> tuple[ca.SX, ca.SX]:
    """Pose x(t) (6: m, rad) and rate ẋ(t) (6: m/s, rad/s) of the cosine polynomial at a grid
    point whose phase angles θ_j = ω_j t + φ_j have the given cosines and sines (6×1 each).

    x_j = x_ini + Δx·s(u), s(u) = 10u³ − 15u⁴ + 6u⁵, u = (cos θ − cos φ)/den.
    """
    start, delta = settings.start_pose, settings.goal_pose - settings.start_pose
    pose, rate = [], []
    for j in range(6):
        omega, cos_phase, inv_den = consts[2, j], consts[3, j], consts[4, j]
        u = (cos_theta[j] - cos_phase) * inv_den
        du = -omega * sin_theta[j] * inv_den
        s = u**3 * (10 + u * (-15 + 6 * u))
        ds = 30 * u**2 * (1 - u) ** 2
        pose.append(start[j] + delta[j] * s)
        rate.append(delta[j] * ds * du)
    return ca.vertcat(*pose), ca.vertcat(*rate)


def _limit_gradient(model: RobotModel, settings: PlanningSettings, q: ca.SX) -> ca.SX:
    """∂H/∂q of Eq. 10 at q clipped to the open joint range (n×1 SX)."""
    lo, hi = model.q_min, model.q_max
    margin = settings.limit_margin * (hi - lo)
    grads = []
    for i in range(model.n_joints):
        qc = ca.fmin(ca.fmax(q[i], lo[i] + margin[i]), hi[i] - margin[i])
        span = hi[i] - lo[i]
        grads.append(span * (2 * qc - hi[i] - lo[i]) / ((hi[i] - qc) ** 2 * (qc - lo[i]) ** 2))
    return ca.vertcat(*grads)


def _clearances(model: RobotModel, settings: PlanningSettings, nodes: dict[str, ca.SX]) -> ca.SX:
    """Clearance d_i of every link to the nearest obstacle (n_links×1, m); ≤ 0 is a collision.

    Capsule: ‖Z − P_v‖ − r_i − r_s with P_v the foot of Z on segment P_a P_b (Eqs. 14–15);
    a zero-length capsule (``start == end``) is a sphere; a node sphere is reported with the
    link it belongs to.
    """
    out = []
    for cap in model.capsules:
        a, b = nodes[cap.start], nodes[cap.end]
        ab = b - a
        spheres = [s for s in model.spheres if s.link == cap.name]
        values = []
        for obs in settings.obstacles:
            z = ca.SX(np.asarray(obs.center, dtype=float))
            if cap.start == cap.end:  # a sphere: the foot is the node (no 0/0)
                offset = z - a
            else:
                lam = ca.fmin(ca.fmax(ca.dot(z - a, ab) / ca.dot(ab, ab), 0), 1)
                offset = z - a - lam * ab
            values.append(ca.norm_2(offset) - cap.radius - obs.radius)
            for sph in spheres:
                values.append(ca.norm_2(z - nodes[sph.node]) - sph.radius - obs.radius)
        d = values[0]
        for v in values[1:]:
            d = ca.fmin(d, v)
        out.append(d)
    return ca.vertcat(*out)


def orientation_error_vee(rot_des: ca.SX, rot: ca.SX, atan2: Atan2 | None = None) -> ca.SX:
    """½·vee(R_d Rᵀ − R R_dᵀ): the small-angle rotation error (3×1, rad), docs/spec.md §4 (``atan2``
    is accepted for the common signature and unused)."""
    m = rot_des @ rot.T
    return 0.5 * ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])


def rotation_angle(rot_des: ca.SX, rot: ca.SX, atan2: Atan2 = ca.atan2) -> ca.SX:
    """Angle (rad) of R_d Rᵀ, computed with ``atan2`` so it is accurate near 0."""
    m = rot_des @ rot.T
    sin_part = ca.norm_2(ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])) / 2
    cos_part = (ca.trace(m) - 1) / 2
    return atan2(sin_part, cos_part)


def orientation_error_rotvec(rot_des: ca.SX, rot: ca.SX, atan2: Atan2 = ca.atan2) -> ca.SX:
    """Rotation vector (axis·angle, 3×1, rad) of R_d Rᵀ; equals the vee form to first order."""
    m = rot_des @ rot.T
    vee = ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])
    sin_part = ca.norm_2(vee) / 2
    angle = atan2(sin_part, (ca.trace(m) - 1) / 2)
    factor = ca.if_else(sin_part < 1e-12, 0.5, angle / (2 * sin_part))
    return factor * vee


_ORIENTATION_ERRORS = {"vee": orientation_error_vee, "rotvec": orientation_error_rotvec}


def _ik_point(model: RobotModel, settings: PlanningSettings, trace: bool) -> ca.Function:
    """The IK at one grid point: ``(q, cos θ, sin θ, consts) -> q̇, cos q, sin q, clearance``
    (n, n, n, n_links), plus the achieved and commanded tool pose with ``trace``.

    q̇ = J⁺(ẋ_d + K_p e) + k(I − J⁺J)∇H = Jᵀ y + k∇H with (JJᵀ + λ²I) y = ẋ_d + K_p e − J k∇H,
    one 6×6 SPD solve and no explicit inverse (docs/spec.md §4).
    """
    n = model.n_joints
    q = ca.SX.sym("q", n)
    cos_theta, sin_theta = ca.SX.sym("cos_theta", 6), ca.SX.sym("sin_theta", 6)
    consts = ca.SX.sym("c", 5, 6)
    sincos = sincos_for(settings.numerics)
    cos_q, sin_q = sincos(q)
    frames = chain_frames(model, local_rotations(model, cos_q, sin_q))
    jac = geometric_jacobian(model, frames)
    pose, rate = _target(settings, consts, cos_theta, sin_theta)
    cos_rpy, sin_rpy = sincos(pose[3:])
    rot_des = rpy_to_matrix(pose[3:], cos_rpy, sin_rpy)
    omega_des = rpy_rate_matrix(cos_rpy, sin_rpy) @ rate[3:]
    rot_err = _ORIENTATION_ERRORS[settings.orientation_error](
        rot_des, frames.tool_rotation, ATAN2_BY_NUMERICS[settings.numerics]
    )
    err = ca.vertcat(pose[:3] - frames.tool_position, rot_err)
    v = ca.vertcat(rate[:3], omega_des) + settings.kp * err
    null = settings.k_null * _limit_gradient(model, settings, q)
    a = jac @ jac.T + settings.damping**2 * ca.SX.eye(6)
    qd = jac.T @ spd_solve(a, v - jac @ null) + null
    clear = _clearances(model, settings, node_positions(model, frames))
    outs = [qd, cos_q, sin_q, clear]
    names = ["qd", "cos_q", "sin_q", "clearance"]
    if trace:
        outs += [frames.tool_position, matrix_to_rpy(frames.tool_rotation), pose[:3], pose[3:]]
        names += ["ee_position", "ee_rpy", "target_position", "target_rpy"]
    return ca.Function(
        "ik_point",
        [q, cos_theta, sin_theta, consts],
        outs,
        ["q", "cos_theta", "sin_theta", "c"],
        names,
    )


def _sample_costs(model: RobotModel, trace: bool) -> ca.Function:
    """Per grid point: Σ|q̇|, Σ|q⃛|, Σ(q̇τ)² with τ by RNEA, and the largest joint-limit
    excursion (rad); the joint angles enter through their cosines and sines from the IK."""
    n = model.n_joints
    q, cos_q, sin_q, qd, qdd, qddd = (
        ca.SX.sym(s, n) for s in ("q", "cos_q", "sin_q", "qd", "qdd", "qddd")
    )
    tau = inverse_dynamics_rotations(model, local_rotations(model, cos_q, sin_q), qd, qdd)
    lo, hi = model.q_min, model.q_max
    excursion = ca.fmax(ca.fmax(q - hi, lo - q), 0)
    viol = excursion[0]
    for i in range(1, n):
        viol = ca.fmax(viol, excursion[i])
    outs = [ca.sum1(ca.fabs(qd)), ca.sum1(ca.fabs(qddd)), ca.sum1((qd * tau) ** 2), viol]
    names = ["abs_qd", "abs_qddd", "power_sq", "limit_excursion"]
    if model.has_actuator_limits:
        outs += [_ratio_excess(qd, model.velocity_max), _ratio_excess(tau, model.effort_max)]
        names += ["speed_excess", "torque_excess"]
    if trace:
        outs.append(tau)
        names.append("tau")
    inputs = [q, cos_q, sin_q, qd, qdd, qddd]
    return ca.Function(
        "sample_costs", inputs, outs, ["q", "cos_q", "sin_q", "qd", "qdd", "qddd"], names
    )


def _ratio_excess(values: ca.SX, limits: np.ndarray) -> ca.SX:
    """max_i |v_i| / limit_i − 1 over the joints with a finite limit (−1 if none has one)."""
    ratios = [
        ca.fabs(values[i]) / float(lim) - 1 for i, lim in enumerate(limits) if np.isfinite(lim)
    ]
    return functools.reduce(ca.fmax, ratios) if ratios else ca.SX(-1.0)


def _final_pose_error(model: RobotModel, settings: PlanningSettings) -> ca.Function:
    sincos = sincos_for(settings.numerics)
    q = ca.SX.sym("q", model.n_joints)
    frames = forward_kinematics(model, q, sincos)
    goal = settings.goal_pose
    pos_err = ca.norm_2(frames.tool_position - goal[:3])
    goal_rpy = ca.SX(goal[3:])  # constants: SX folds their cos/sin when the graph is built
    rot_goal = rpy_to_matrix(goal_rpy, *sincos(goal_rpy))
    ang_err = rotation_angle(rot_goal, frames.tool_rotation, ATAN2_BY_NUMERICS[settings.numerics])
    return ca.Function("final_pose_error", [q], [pos_err, ang_err], ["q"], ["pos_err", "ang_err"])


# Finite-difference stencils on q̇ (O(dt²)): central inside, one-sided second order at the ends.
def _central(qd_next: Any, qd_mid: Any, qd_prev: Any, dt: float) -> tuple[Any, Any]:
    return (qd_next - qd_prev) / (2 * dt), (qd_next - 2 * qd_mid + qd_prev) / dt**2


def _one_sided(qd0: Any, qd1: Any, qd2: Any, qd3: Any, dt: float, sign: float) -> tuple[Any, Any]:
    """At an end point 0 with neighbours 1, 2, 3 inward; ``sign`` −1 when the neighbours lie
    earlier in time (the t_f end), which flips the first derivative only."""
    qdd = sign * (-3 * qd0 + 4 * qd1 - qd2) / (2 * dt)
    qddd = (2 * qd0 - 5 * qd1 + 4 * qd2 - qd3) / dt**2
    return qdd, qddd


class _State:
    """Layout of the fold's state vector (all SX/MX columns)."""

    def __init__(self, n: int, actuator: bool = False) -> None:
        sizes = [
            ("q", n),  # q_m
            ("cos_theta", 6),  # phase angles at t_m
            ("sin_theta", 6),
            ("q_prev", n),  # q_{m-1} and its cosines/sines (shared with the RNEA)
            ("cos_prev", n),
            ("sin_prev", n),
            ("qd1", n),  # q̇_{m-1}
            ("qd2", n),  # q̇_{m-2}
            ("qd3", n),  # q̇_{m-3}
            ("qd4", n),  # q̇_{m-4} (for the t_f stencil)
            ("sums", 3),  # Σ_n Σ|q̇|, Σ_n Σ|q⃛|, Σ_n Σ(q̇τ)² (trapezoid end weights added later)
            ("d_min", 1),
            ("excursion", 1),
            # the per-rollout constants (5×6, column-major) ride along in the state: a fold's
            # other inputs are per step, so passing them there would make CasADi store one
            # copy per step (N × 30 values of work memory per rollout, per SIMD lane)
            ("consts", 30),
        ]
        if actuator:
            sizes.append(("actuator", 2))  # running maxima of the speed and torque excesses
        self.slices: dict[str, slice] = {}
        start = 0
        for name, size in sizes:
            self.slices[name] = slice(start, start + size)
            start += size
        self.size = start

    def split(self, x: Any) -> dict[str, Any]:
        return {k: x[s] for k, s in self.slices.items()}

    def join(self, parts: dict[str, Any]) -> Any:
        cat = ca.vertcat
        return cat(*(parts[k] for k in self.slices))


def _fold_body(
    model: RobotModel,
    settings: PlanningSettings,
    state: _State,
    ik: ca.Function,
    costs: ca.Function,
    trace: bool,
) -> ca.Function:
    """One step m of the time loop (SX): IK at q_m, the costs of sample m − 1 by central
    differences, running sums and minima, and the Euler step to q_{m+1}."""
    dt = settings.dt
    x = ca.SX.sym("state", state.size)
    s = state.split(x)
    consts = ca.reshape(s["consts"], 5, 6)
    ik_out = ik(s["q"], s["cos_theta"], s["sin_theta"], consts)
    qd, cos_q, sin_q, clear = ik_out[:4]
    qdd, qddd = _central(qd, s["qd1"], s["qd2"], dt)
    cost = costs(s["q_prev"], s["cos_prev"], s["sin_prev"], s["qd1"], qdd, qddd)
    c_step, s_step = consts[0, :].T, consts[1, :].T
    nxt = {
        "q": s["q"] + dt * qd,
        "cos_theta": s["cos_theta"] * c_step - s["sin_theta"] * s_step,
        "sin_theta": s["sin_theta"] * c_step + s["cos_theta"] * s_step,
        "q_prev": s["q"],
        "cos_prev": cos_q,
        "sin_prev": sin_q,
        "qd1": qd,
        "qd2": s["qd1"],
        "qd3": s["qd2"],
        "qd4": s["qd3"],
        "sums": s["sums"] + ca.vertcat(cost[0], cost[1], cost[2]),
        "d_min": ca.fmin(s["d_min"], ca.mmin(clear)),
        "excursion": ca.fmax(s["excursion"], cost[3]),
        "consts": s["consts"],
    }
    if "actuator" in state.slices:
        nxt["actuator"] = ca.fmax(s["actuator"], ca.vertcat(cost[4], cost[5]))
    outs = [state.join(nxt)]
    names = ["next_state"]
    if trace:
        # per step: quantities at t_m, then the derivatives and torque of sample m − 1
        outs += [s["q"], qd, clear, *ik_out[4:8], qdd, qddd, cost[-1]]
        names += ["q", "qd", "clearance", "ee_position", "ee_rpy", "target_position",
                  "target_rpy", "qdd_prev", "qddd_prev", "tau_prev"]  # fmt: skip
    return ca.Function("fold_body", [x], outs, ["state"], names)


@dataclass(frozen=True)
class Rollout:
    """A single-rollout CasADi function ``xi (12×1) -> F (3×1), G (m×1)[, traces]`` with the m
    constraints of :func:`constraint_names`."""

    function: ca.Function
    trace: bool


@dataclass(frozen=True)
class _StepFunctions:
    """The SX functions a rollout calls, built once per (model, settings, trace).

    ``constants``: ξ (12) → consts (5×6), initial phase state (12); ``ik``: see
    :func:`_ik_point`; ``costs``: see :func:`_sample_costs`; ``final``: q (n) → position error
    (m), angle error (rad); ``body``: one step of the time loop over the state ``layout``.
    """

    constants: ca.Function
    ik: ca.Function
    costs: ca.Function
    final: ca.Function
    layout: _State
    body: ca.Function


def _step_functions(model: RobotModel, settings: PlanningSettings, trace: bool) -> _StepFunctions:
    """The SX stages of the rollout of ``model`` under ``settings``."""
    xi = ca.SX.sym("xi", N_VAR)
    constants = ca.Function("trajectory_constants", [xi], list(_trajectory_constants(settings, xi)))
    ik = _ik_point(model, settings, trace)
    costs = _sample_costs(model, trace)
    final = _final_pose_error(model, settings)
    layout = _State(model.n_joints, model.has_actuator_limits)
    body = _fold_body(model, settings, layout, ik, costs, trace)
    return _StepFunctions(constants, ik, costs, final, layout, body)


def _advance_phase(cos_t: Any, sin_t: Any, c_step: Any, s_step: Any) -> tuple[Any, Any]:
    """cos, sin of θ + ω·dt from those of θ (each 6×1) by the exact per-step rotation."""
    return cos_t * c_step - sin_t * s_step, sin_t * c_step + cos_t * s_step


@dataclass(frozen=True)
class _Prologue:
    """The IK at grid points t_0..t_3 (MX), listed by grid point.

    ``q``, ``qd``, ``cos_q``, ``sin_q``: n×1 each (rad, rad/s); ``clearance``: n_links×1 (m);
    ``poses``: the four trace poses of :func:`_ik_point` (empty without ``trace``);
    ``cos_theta2``, ``sin_theta2``: the phase state at t_2 (6×1 each), where the fold starts.
    """

    q: list[Any]
    qd: list[Any]
    cos_q: list[Any]
    sin_q: list[Any]
    clearance: list[Any]
    poses: list[Any]
    cos_theta2: Any
    sin_theta2: Any


def _prologue(ik: ca.Function, settings: PlanningSettings, consts: Any, phase0: Any) -> _Prologue:
    """Grid points 0..3 by the same IK function (calls, not copies, in the C code): the t_0
    stencil needs q̇_0..q̇_3, and the fold takes over at t_2 with q_1, q̇_0, q̇_1 behind it."""
    dt = settings.dt
    c_step, s_step = consts[0, :].T, consts[1, :].T
    q_pts, qd_pts, cq_pts, sq_pts, clears, poses = [], [], [], [], [], []
    q = ca.MX(ca.DM(settings.q_init))
    cos_t, sin_t = phase0[:6], phase0[6:]
    for m in range(4):
        out = ik(q, cos_t, sin_t, consts)
        q_pts.append(q)
        qd_pts.append(out[0])
        cq_pts.append(out[1])
        sq_pts.append(out[2])
        clears.append(out[3])
        poses.append(out[4:8])
        if m == 1:
            # the same value as the loop's next phase, but a node of its own: sharing it would
            # change the generated C source and with it every compiled cache key
            cos2, sin2 = _advance_phase(cos_t, sin_t, c_step, s_step)
        q = q + dt * out[0]
        cos_t, sin_t = _advance_phase(cos_t, sin_t, c_step, s_step)
    return _Prologue(q_pts, qd_pts, cq_pts, sq_pts, clears, poses, cos2, sin2)


@dataclass(frozen=True)
class _EndSample:
    """An end sample's one-sided derivatives q̈ (n×1, rad/s²), q⃛ (n×1, rad/s³) and the outputs
    of ``costs`` there (sums, excursion[, actuator excesses][, τ])."""

    qdd: Any
    qddd: Any
    cost: Any


def _start_sample(costs: ca.Function, pro: _Prologue, dt: float) -> _EndSample:
    """Sample 0 with the t_0 stencil on q̇_0..q̇_3."""
    qdd, qddd = _one_sided(pro.qd[0], pro.qd[1], pro.qd[2], pro.qd[3], dt, sign=1.0)
    return _EndSample(qdd, qddd, costs(pro.q[0], pro.cos_q[0], pro.sin_q[0], pro.qd[0], qdd, qddd))


def _final_sample(costs: ca.Function, s: dict[str, Any], dt: float) -> _EndSample:
    """Sample N with the t_f stencil (neighbours earlier in time) on the fold's last state."""
    qdd, qddd = _one_sided(s["qd1"], s["qd2"], s["qd3"], s["qd4"], dt, sign=-1.0)
    cost = costs(s["q_prev"], s["cos_prev"], s["sin_prev"], s["qd1"], qdd, qddd)
    return _EndSample(qdd, qddd, cost)


def _initial_state(layout: _State, pro: _Prologue, start: _EndSample, consts: Any) -> Any:
    """The fold's state at m = 2 (``layout.size``×1 MX): sample 0's costs already summed, and
    the clearances of t_0 and t_1 in the minimum."""
    zeros = ca.MX.zeros(pro.qd[0].shape[0], 1)
    cost = start.cost
    parts = {
        "q": pro.q[2],
        "cos_theta": pro.cos_theta2,
        "sin_theta": pro.sin_theta2,
        "q_prev": pro.q[1],
        "cos_prev": pro.cos_q[1],
        "sin_prev": pro.sin_q[1],
        "qd1": pro.qd[1],
        "qd2": pro.qd[0],
        "qd3": zeros,  # q̇_{-1}, q̇_{-2} do not exist; only the t_f stencil reads these slots
        "qd4": zeros,
        "sums": ca.vertcat(cost[0], cost[1], cost[2]),
        "d_min": ca.fmin(ca.mmin(pro.clearance[0]), ca.mmin(pro.clearance[1])),
        "excursion": cost[3],
        "consts": ca.vec(consts),
    }
    if "actuator" in layout.slices:
        parts["actuator"] = ca.vertcat(cost[4], cost[5])
    return layout.join(parts)


def _time_loop(body: ca.Function, init: Any, n_iter: int, trace: bool) -> tuple[Any, list[Any]]:
    """Run ``body`` for ``n_iter`` steps from ``init``: the last state, and with ``trace`` the
    per-step outputs of ``mapaccum`` (each k × n_iter; empty without)."""
    if trace:
        loop = body.mapaccum("time_loop", n_iter)(init)
        return loop[0][:, n_iter - 1], loop
    return body.fold(n_iter)(init), []


def _objectives(settings: PlanningSettings, s: dict[str, Any], start: Any, end: Any) -> Any:
    """F (3×1 MX): f1 (rad/s), f2 (rad/s³), f3 (W² s) from the last state ``s`` and the costs
    of samples 0 (``start``) and N (``end``); the trapezoid halves the two end weights of f3."""
    n_pts = settings.n_steps + 1
    sums = s["sums"] + ca.vertcat(end[0], end[1], end[2])
    d_min = s["d_min"]
    obt = ca.if_else(d_min > 0, -settings.penalty_scale_clear * d_min, settings.penalty_collision)
    f1 = sums[0] / n_pts + obt
    f2 = sums[1] / n_pts
    f3 = settings.dt * (sums[2] - 0.5 * (start[2] + end[2]))
    return ca.vertcat(f1, f2, f3)


def _final_pose_constraint(settings: PlanningSettings, final: ca.Function, q_final: Any) -> Any:
    """g3 (m): the position error beyond tol_p, or the orientation error beyond tol_θ scaled to
    metres, whichever is larger, at the joint angles ``q_final`` (n×1) of t_f."""
    pos_err, ang_err = final(q_final)
    tol_ang = np.deg2rad(settings.tol_orientation_deg)
    return ca.fmax(
        pos_err - settings.tol_position,
        (settings.tol_position / tol_ang) * (ang_err - tol_ang),
    )


def _constraints(s: dict[str, Any], end: Any, g3: Any, actuator: bool) -> Any:
    """G (m×1 MX) in the order of :func:`constraint_names`, from the last state ``s`` and the
    costs ``end`` of sample N."""
    g = ca.vertcat(-s["d_min"], ca.fmax(s["excursion"], end[3]), g3)
    if actuator:
        g = ca.vertcat(g, ca.fmax(s["actuator"], ca.vertcat(end[4], end[5])))
    return g


def _trace_histories(
    body: ca.Function, loop: list[Any], pro: _Prologue, start: _EndSample, end: _EndSample
) -> list[Any]:
    """The arrays of :data:`TRACE_OUTPUTS`, each k × (N+1): t_0 and t_1 from the prologue, the
    rest from the fold (which reports the derivatives and torque of sample m − 1), and the
    samples 0 and N of the derivatives and torques from the end stencils."""
    per = dict(zip(body.name_out(), loop, strict=True))
    q_all = ca.horzcat(pro.q[0], pro.q[1], per["q"])
    qd_all = ca.horzcat(pro.qd[0], pro.qd[1], per["qd"])
    qdd_all = ca.horzcat(start.qdd, per["qdd_prev"], end.qdd)
    qddd_all = ca.horzcat(start.qddd, per["qddd_prev"], end.qddd)
    tau_all = ca.horzcat(start.cost[-1], per["tau_prev"], end.cost[-1])
    pose_all = [
        ca.horzcat(pro.poses[0][k], pro.poses[1][k], per[key])
        for k, key in enumerate(("ee_position", "ee_rpy", "target_position", "target_rpy"))
    ]
    clear_all = ca.horzcat(pro.clearance[0], pro.clearance[1], per["clearance"])
    return [q_all, qd_all, qdd_all, qddd_all, tau_all, *pose_all, clear_all]


def build_rollout(model: RobotModel, settings: PlanningSettings, trace: bool = False) -> Rollout:
    """The whole rollout of one decision vector ξ = [T_1..T_6 (s), φ_1..φ_6 (rad)] as an MX
    Function. With ``trace`` it also returns the arrays of :data:`TRACE_OUTPUTS`, each
    (k × (N+1)) with k = 7 for joint quantities, 3 for poses and n_links for clearances.

    Structure: a prologue evaluates the IK at t_0..t_3 (the t_0 stencil needs q̇_0..q̇_3) and
    the costs of sample 0; a ``fold`` (``mapaccum`` with ``trace``) of the SX step function runs
    m = 2..N, each step adding the costs of sample m − 1; an epilogue adds sample N with the
    t_f stencil and the final-pose error. Only running sums cross the loop, so the compiled
    rollout needs a few hundred bytes of state whatever N is.
    """
    fns = _step_functions(model, settings, trace)
    xi = ca.MX.sym("xi", N_VAR)
    consts, phase0 = fns.constants(xi)
    pro = _prologue(fns.ik, settings, consts, phase0)
    start = _start_sample(fns.costs, pro, settings.dt)
    init = _initial_state(fns.layout, pro, start, consts)
    last, loop = _time_loop(fns.body, init, settings.n_steps - 1, trace)  # m = 2..N
    s = fns.layout.split(last)
    end = _final_sample(fns.costs, s, settings.dt)
    f = _objectives(settings, s, start.cost, end.cost)
    g3 = _final_pose_constraint(settings, fns.final, s["q_prev"])
    g = _constraints(s, end.cost, g3, model.has_actuator_limits)
    outs, names = [f, g], ["F", "G"]
    if trace:
        outs += _trace_histories(fns.body, loop, pro, start, end)
        names += list(TRACE_OUTPUTS)
    return Rollout(ca.Function("rollout", [xi], outs, ["xi"], names), trace)


def step_operations(model: RobotModel, settings: PlanningSettings) -> dict[str, int]:
    """Where one time step's arithmetic goes: CasADi SX instruction counts of the IK at a grid
    point split into forward kinematics, Jacobian, the damped least-squares solve with the
    null-space term (the rest of the IK) and the collision clearance, and of the per-sample
    costs (the RNEA and the sums). For ``bench perf``; counts, not timings."""
    q = ca.SX.sym("q", model.n_joints)
    frames = forward_kinematics(model, q, sincos_for(settings.numerics))
    pose = ca.vertcat(ca.vec(frames.tool_rotation), frames.tool_position)
    fk = ca.Function("fk", [q], [pose]).n_instructions()
    jac = ca.Function("fkj", [q], [pose, geometric_jacobian(model, frames)]).n_instructions()
    clear = ca.Function(
        "fkc", [q], [pose, _clearances(model, settings, node_positions(model, frames))]
    ).n_instructions()
    ik = _ik_point(model, settings, trace=False).n_instructions()
    costs = _sample_costs(model, trace=False).n_instructions()
    return {
        "forward kinematics": fk,
        "Jacobian": jac - fk,
        "clearance": clear - fk,
        "IK solve and target": ik - jac - (clear - fk),
        "RNEA and costs": costs,
    }
