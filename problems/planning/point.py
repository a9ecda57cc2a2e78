"""What one grid point of the rollout computes, as CasADi SX functions (docs/spec.md §3–§6).

The physics of the rollout, free of time stepping: :mod:`problems.planning.step` advances these
from one grid point to the next and :mod:`problems.planning.rollout` assembles them over the grid.

1. :func:`trajectory_constants` (per rollout): ω_j = 2π/T_j, φ_j, cos φ_j, the guarded
   reciprocal of the cosine polynomial's denominator and the per-step rotation (cos ω dt,
   sin ω dt) that advances the phase angles exactly, for the six pose coordinates;
   :func:`target` is the pose and rate of the cosine polynomial at one grid point.
2. :func:`ik_point` (per grid point): target pose and rate at t_m, tool pose and 6×7 Jacobian at
   q_m, closed-loop damped-least-squares IK with the null-space joint-limit term giving q̇_m
   (one :func:`spd_solve`), and the clearance of every link at q_m (:func:`clearances`).
3. :func:`sample_costs` (per grid point): Σ|q̇|, Σ|q⃛|, Σ(q̇_i τ_i)² with τ by RNEA, the
   joint-limit excursion and, for a robot with actuator limits, the speed and torque excesses,
   from q, q̇, q̈, q⃛ of one sample.
4. :func:`final_pose_error` (once, at t_f): the position error and the angle of R_des·R(t_f)ᵀ.

Every cosine and sine in the graph (joint angles, commanded roll-pitch-yaw, the phase
constants, the final pose) comes from ``sincos_for(settings.numerics)`` and every atan2 (the
final orientation error; with ``orientation_error="rotvec"`` one per IK step) from
``ATAN2_BY_NUMERICS``: libm's for version 1, the in-graph polynomials of
:mod:`problems.robot.trig` for version 2, so that with version 2 the F and G of every
evaluation path (VM, scalar C, SIMD) consist of IEEE basic operations only and are the same
bits on every machine. Only the trace outputs' roll-pitch-yaw (plots) still call libm's atan2.

:func:`step_operations` counts the SX instructions of these functions for ``bench perf``.
"""

from __future__ import annotations

import functools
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
from .geometry import box_distance, point_segment_distance, segment_box_distance, segment_distance
from .scene import ObstacleTerms, SceneLayout, constant_obstacles, folded_dot
from .settings import PlanningSettings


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


def trajectory_constants(settings: PlanningSettings, xi: ca.SX) -> tuple[ca.SX, ca.SX]:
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


def target(
    settings: PlanningSettings,
    consts: ca.SX,
    cos_theta: ca.SX,
    sin_theta: ca.SX,
    start_delta: tuple[ca.SX, ca.SX] | None = None,
    fixed: tuple[bool, ...] = (False,) * 6,
) -> tuple[ca.SX, ca.SX]:
    """Pose x(t) (6: m, rad) and rate ẋ(t) (6: m/s, rad/s) of the cosine polynomial at a grid
    point whose phase angles θ_j = ω_j t + φ_j have the given cosines and sines (6×1 each).

    x_j = x_ini + Δx·s(u), s(u) = 10u³ − 15u⁴ + 6u⁵, u = (cos θ − cos φ)/den; x_ini and Δx are
    the settings' constants, or the scene parameters ``start_delta`` (6×1 SX each); a
    coordinate marked in ``fixed`` is x_ini with rate 0 (what SX makes of x_ini + 0·s).
    """
    start: Any
    delta: Any
    if start_delta is None:
        start, delta = settings.start_pose, settings.goal_pose - settings.start_pose
    else:
        start, delta = start_delta
    pose, rate = [], []
    for j in range(6):
        omega, cos_phase, inv_den = consts[2, j], consts[3, j], consts[4, j]
        u = (cos_theta[j] - cos_phase) * inv_den
        du = -omega * sin_theta[j] * inv_den
        if fixed[j]:
            pose.append(start[j])
            rate.append(ca.SX(0.0))
            continue
        s = u**3 * (10 + u * (-15 + 6 * u))
        ds = 30 * u**2 * (1 - u) ** 2
        pose.append(start[j] + delta[j] * s)
        rate.append(delta[j] * ds * du)
    return ca.vertcat(*pose), ca.vertcat(*rate)


def _limit_gradient(model: RobotModel, settings: PlanningSettings, q: ca.SX) -> ca.SX:
    """∂H/∂q of Eq. 10 at q clipped to the open joint range (n×1 SX); 0 for a joint without
    position limits."""
    lo, hi = model.q_min, model.q_max
    grads = []
    for i in range(model.n_joints):
        if not np.isfinite(hi[i] - lo[i]):  # a continuous joint: no limit to keep away from
            grads.append(ca.SX(0.0))
            continue
        margin = settings.limit_margin * (hi[i] - lo[i])
        qc = ca.fmin(ca.fmax(q[i], lo[i] + margin), hi[i] - margin)
        span = hi[i] - lo[i]
        grads.append(span * (2 * qc - hi[i] - lo[i]) / ((hi[i] - qc) ** 2 * (qc - lo[i]) ** 2))
    return ca.vertcat(*grads)


def clearances(
    model: RobotModel,
    settings: PlanningSettings,
    nodes: dict[str, ca.SX],
    obstacles: list[ObstacleTerms] | None = None,
) -> ca.SX:
    """Clearance d_i of every link to the nearest obstacle (n_links×1, m); ≤ 0 is a collision.

    Link capsule against a sphere: ‖Z − P_v‖ − r_i − r_s with P_v the foot of Z on segment
    P_a P_b (Eqs. 14–15); against a capsule obstacle: the distance of the two axes minus both
    radii (:func:`~problems.planning.geometry.segment_distance`); against a box: a lower bound
    on the link axis' signed distance to the box, within 0.3 % of the link's length
    (:func:`~problems.planning.geometry.segment_box_distance`), minus both radii. A zero-length link capsule
    (``start == end``) and a node sphere are points with a radius; a node sphere is reported
    with the link it belongs to. ``obstacles`` defaults to those of ``settings`` as constants
    (:func:`~problems.planning.scene.constant_obstacles`).
    """
    constant = obstacles is None
    if obstacles is None:
        obstacles = constant_obstacles(settings)
    out = []
    for cap in model.capsules:
        a, b = nodes[cap.start], nodes[cap.end]
        ab = b - a
        spheres = [s for s in model.spheres if s.link == cap.name]
        values = []
        for obs in obstacles:
            if obs.kind == "sphere":
                (z,) = obs.points
                if cap.start == cap.end:  # a sphere: the foot is the node (no 0/0)
                    offset = z - a
                else:
                    along = ca.dot(z - a, ab) if constant else folded_dot(z - a, ab, a)
                    lam = ca.fmin(ca.fmax(along / ca.dot(ab, ab), 0), 1)
                    offset = z - a - lam * ab
                values.append(ca.norm_2(offset) - cap.radius - obs.radius)
                for sph in spheres:
                    values.append(ca.norm_2(z - nodes[sph.node]) - sph.radius - obs.radius)
                continue
            if obs.kind == "box":
                centre, axes, half = obs.points
                if cap.start == cap.end:
                    gap = box_distance(a, centre, axes, half)
                else:
                    gap = segment_box_distance(a, b, centre, axes, half)
                values.append(gap - cap.radius - obs.radius)
                for sph in spheres:
                    values.append(
                        box_distance(nodes[sph.node], centre, axes, half) - sph.radius - obs.radius
                    )
                continue
            s0, s1 = obs.points
            if cap.start == cap.end:
                axis = point_segment_distance(a, s0, s1)
            else:
                axis = segment_distance(a, b, s0, s1)
            values.append(axis - cap.radius - obs.radius)
            for sph in spheres:
                values.append(
                    point_segment_distance(nodes[sph.node], s0, s1) - sph.radius - obs.radius
                )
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


def ik_point(
    model: RobotModel, settings: PlanningSettings, trace: bool, scene: SceneLayout | None = None
) -> ca.Function:
    """The IK at one grid point: ``(q, cos θ, sin θ, consts) -> q̇, cos q, sin q, clearance``
    (n, n, n, n_links), plus the achieved and commanded tool pose with ``trace``. With a
    ``scene`` layout a fifth input ``scene`` (``scene.fold_size``) carries the obstacles, start
    pose and goal − start; without, they are the settings' constants.

    q̇ = J⁺(ẋ_d + K_p e) + k(I − J⁺J)∇H = Jᵀ y + k∇H with (JJᵀ + λ²I) y = ẋ_d + K_p e − J k∇H,
    one 6×6 SPD solve and no explicit inverse (docs/spec.md §4).
    """
    n = model.n_joints
    q = ca.SX.sym("q", n)
    cos_theta, sin_theta = ca.SX.sym("cos_theta", 6), ca.SX.sym("sin_theta", 6)
    consts = ca.SX.sym("c", 5, 6)
    inputs, labels = [q, cos_theta, sin_theta, consts], ["q", "cos_theta", "sin_theta", "c"]
    obstacles, start_delta, fixed_sincos = None, None, {}
    fixed: tuple[bool, ...] = (False,) * 6
    if scene is not None:
        fold = ca.SX.sym("scene", scene.fold_size)
        obstacles, start_delta = scene.obstacles(fold), scene.target_terms(fold)
        fixed, fixed_sincos = scene.fixed, scene.fixed_sincos(fold)
        inputs.append(fold)
        labels.append("scene")
    sincos = sincos_for(settings.numerics)
    cos_q, sin_q = sincos(q)
    frames = chain_frames(model, local_rotations(model, cos_q, sin_q))
    jac = geometric_jacobian(model, frames)
    pose, rate = target(settings, consts, cos_theta, sin_theta, start_delta, fixed)
    cos_rpy, sin_rpy = sincos(pose[3:])
    if fixed_sincos:  # the fixed angles' cos and sin are parameters, as constants they fold
        cos_rpy = ca.vertcat(
            *(fixed_sincos[j][0] if j in fixed_sincos else cos_rpy[j] for j in range(3))
        )
        sin_rpy = ca.vertcat(
            *(fixed_sincos[j][1] if j in fixed_sincos else sin_rpy[j] for j in range(3))
        )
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
    clear = clearances(model, settings, node_positions(model, frames), obstacles)
    outs = [qd, cos_q, sin_q, clear]
    names = ["qd", "cos_q", "sin_q", "clearance"]
    if trace:
        outs += [frames.tool_position, matrix_to_rpy(frames.tool_rotation), pose[:3], pose[3:]]
        names += ["ee_position", "ee_rpy", "target_position", "target_rpy"]
    return ca.Function("ik_point", inputs, outs, labels, names)


def sample_costs(model: RobotModel, trace: bool) -> ca.Function:
    """Per grid point: Σ|q̇|, Σ|q⃛|, Σ(q̇τ)² with τ by RNEA, and the largest joint-limit
    excursion (rad); the joint angles enter through their cosines and sines from the IK."""
    n = model.n_joints
    q, cos_q, sin_q, qd, qdd, qddd = (
        ca.SX.sym(s, n) for s in ("q", "cos_q", "sin_q", "qd", "qdd", "qddd")
    )
    tau = inverse_dynamics_rotations(model, local_rotations(model, cos_q, sin_q), qd, qdd)
    lo, hi = model.q_min, model.q_max
    # the largest excursion over the joints with limits (a continuous joint has none)
    limited = [i for i in range(n) if np.isfinite(hi[i] - lo[i])]
    excursion = [ca.fmax(ca.fmax(q[i] - hi[i], lo[i] - q[i]), 0) for i in limited]
    viol = excursion[0] if excursion else ca.SX(0.0)
    for term in excursion[1:]:
        viol = ca.fmax(viol, term)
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


def final_pose_error(
    model: RobotModel, settings: PlanningSettings, parametric: bool = False
) -> ca.Function:
    """At t_f: ``q (n) -> pos_err (m), ang_err (rad)``, the distance of the tool from the goal
    position and the angle of R_des·R(t_f)ᵀ (its atan2 by the numerics' version). With
    ``parametric`` the goal is two more inputs, ``goal_position`` (3, m) and ``goal_rotation``
    (3×3, :func:`~problems.planning.scene.goal_rotation`), instead of the settings' constants."""
    sincos = sincos_for(settings.numerics)
    q = ca.SX.sym("q", model.n_joints)
    frames = forward_kinematics(model, q, sincos)
    inputs, labels = [q], ["q"]
    goal_position: Any
    if parametric:
        goal_position, rot_goal = ca.SX.sym("goal_position", 3), ca.SX.sym("goal_rotation", 3, 3)
        inputs += [goal_position, rot_goal]
        labels += ["goal_position", "goal_rotation"]
    else:
        goal = settings.goal_pose
        goal_position = goal[:3]
        goal_rpy = ca.SX(goal[3:])  # constants: SX folds their cos/sin when the graph is built
        rot_goal = rpy_to_matrix(goal_rpy, *sincos(goal_rpy))
    pos_err = ca.norm_2(frames.tool_position - goal_position)
    ang_err = rotation_angle(rot_goal, frames.tool_rotation, ATAN2_BY_NUMERICS[settings.numerics])
    return ca.Function(
        "final_pose_error", inputs, [pos_err, ang_err], labels, ["pos_err", "ang_err"]
    )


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
        "fkc", [q], [pose, clearances(model, settings, node_positions(model, frames))]
    ).n_instructions()
    ik = ik_point(model, settings, trace=False).n_instructions()
    costs = sample_costs(model, trace=False).n_instructions()
    return {
        "forward kinematics": fk,
        "Jacobian": jac - fk,
        "clearance": clear - fk,
        "IK solve and target": ik - jac - (clear - fk),
        "RNEA and costs": costs,
    }
