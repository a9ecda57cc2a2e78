"""Independent NumPy implementation of the planning rollout, vectorised over a population.

This is the baseline of the performance benchmark and an independent cross-check of the CasADi
product path :mod:`problems.planning.rollout`, whose module docstring and those of
:mod:`problems.planning.point` and :mod:`problems.planning.step` fix every numerical
convention reproduced here (docs/spec.md §3–§6). It reads the robot only as data
(:class:`~problems.robot.model.RobotModel`) and shares no code with ``problems.robot`` or
``problems.planning`` beyond the two data classes; nothing in ``problems/`` may import it.

Layout: arrays carry the population in a leading axis of length P; the IK ODE is integrated by
one Python loop over the N + 1 grid points t_n = n·dt (each iteration handles the whole
population at once), and everything after it (finite differences, RNEA, reductions) is
vectorised over time and population together.

Units: m, rad, s, kg, N·m. Joint arrays end in an axis of length n (= ``model.n_joints``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from problems.planning.settings import PlanningSettings, Sphere
from problems.robot.model import RobotModel

FloatArray = NDArray[np.float64]
#: How the phase angles θ_j(t_n) are obtained; see :class:`_CosinePolynomial`.
PhaseScheme = Literal["recurrence", "direct"]

#: Upper bound on the samples (time × population) handled by one batched RNEA call, so the
#: stacked 3×3 rotations of all joints stay in the tens of MB even for P = 1000, N = 400.
_RNEA_CHUNK = 1 << 16


# --- small batched linear algebra -------------------------------------------------------------
def _mv(mat: FloatArray, vec: FloatArray) -> FloatArray:
    """Batched matrix–vector product: (..., r, c) × (..., c) -> (..., r)."""
    # Measured ~3× faster than np.matmul on (65536, 3, 3) stacks, which dominate the RNEA.
    return np.einsum("...ij,...j->...i", mat, vec)


def _mtv(mat: FloatArray, vec: FloatArray) -> FloatArray:
    """Batched transposed product: (..., c, r)ᵀ × (..., c) -> (..., r)."""
    return np.einsum("...ji,...j->...i", mat, vec)


def _skew(vec: np.ndarray) -> FloatArray:
    """Cross-product matrix [k]× of a single 3-vector, (3, 3)."""
    x, y, z = (float(v) for v in vec)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _unit_axes(model: RobotModel) -> FloatArray:
    """Unit joint axes in their own frames, (n, 3)."""
    axes = np.array([joint.axis for joint in model.joints], dtype=float)
    return axes / np.linalg.norm(axes, axis=1, keepdims=True)


# --- kinematics ---------------------------------------------------------------------------------
def joint_rotations(model: RobotModel, q: FloatArray) -> FloatArray:
    """Rotation of frame i in frame i−1, M_i.rotation · Rot(axis_i, q_i), for q (..., n) rad.

    Returns (..., n, 3, 3). Rodrigues' formula I + sin q·K + (1 − cos q)·K² is premultiplied by
    the constant placement rotation so only two scalar fields vary per sample.
    """
    cos_q, sin_q = np.cos(q), np.sin(q)
    out = np.empty((*q.shape, 3, 3))
    for i, (joint, axis) in enumerate(zip(model.joints, _unit_axes(model), strict=True)):
        base = np.asarray(joint.placement.rotation, dtype=float)
        k = _skew(axis)
        out[..., i, :, :] = (
            base
            + sin_q[..., i, None, None] * (base @ k)
            + (1.0 - cos_q[..., i, None, None]) * (base @ k @ k)
        )
    return out


def frame_poses(model: RobotModel, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Poses in the base frame of every frame for joint angles q (..., n) rad.

    Returns rotations (..., n + 2, 3, 3) and origins (..., n + 2, 3) m of frames 0 (base),
    1..n (joint frames, after the joint's rotation) and n + 1 (tool).
    """
    n = model.n_joints
    local = joint_rotations(model, q)
    batch = q.shape[:-1]
    rot = np.empty((*batch, n + 2, 3, 3))
    pos = np.empty((*batch, n + 2, 3))
    rot[..., 0, :, :] = np.eye(3)
    pos[..., 0, :] = 0.0
    for i, joint in enumerate(model.joints):
        # The placement translation is expressed in the parent frame, before the joint turns.
        pos[..., i + 1, :] = pos[..., i, :] + _mv(
            rot[..., i, :, :], np.asarray(joint.placement.translation, dtype=float)
        )
        rot[..., i + 1, :, :] = np.matmul(rot[..., i, :, :], local[..., i, :, :])
    tool_t = np.asarray(model.tool.translation, dtype=float)
    pos[..., n + 1, :] = pos[..., n, :] + _mv(rot[..., n, :, :], tool_t)
    rot[..., n + 1, :, :] = np.matmul(rot[..., n, :, :], np.asarray(model.tool.rotation))
    return rot, pos


def tool_jacobian(model: RobotModel, rot: FloatArray, pos: FloatArray) -> FloatArray:
    """Geometric Jacobian of the tool frame from :func:`frame_poses` output, (..., 6, n).

    Rows 0–2: linear velocity (m/s) of the tool origin, rows 3–5: angular velocity (rad/s), both
    in the base frame, per unit joint rate (rad/s).
    """
    n = model.n_joints
    axes = _unit_axes(model)
    # Joint i's axis is fixed in frame i, which its own rotation does not move.
    z = np.stack([_mv(rot[..., i + 1, :, :], axes[i]) for i in range(n)], axis=-1)
    lever = pos[..., n + 1, :, None] - np.moveaxis(pos[..., 1 : n + 1, :], -2, -1)
    linear = np.cross(z, lever, axis=-2)
    return np.concatenate([linear, z], axis=-2)


def node_positions(model: RobotModel, rot: FloatArray, pos: FloatArray) -> dict[str, FloatArray]:
    """Base-frame position (..., 3) m of every collision node, by name."""
    return {
        node.name: pos[..., node.frame, :]
        + _mv(rot[..., node.frame, :, :], np.asarray(node.offset, dtype=float))
        for node in model.nodes
    }


def link_clearances(
    model: RobotModel, settings: PlanningSettings, rot: FloatArray, pos: FloatArray
) -> FloatArray:
    """Clearance (m) of every capsule link to the nearest obstacle, (..., n_links); ≤ 0 collides.

    Per link: the minimum over obstacles of the capsule's point-to-segment distance minus both
    radii, and of the distances of the node spheres reported with that link (docs/spec.md §5).
    Spheres only: a scene with capsule obstacles raises ``ValueError``.
    """
    spheres_only = [obs for obs in settings.obstacles if isinstance(obs, Sphere)]
    if len(spheres_only) != len(settings.obstacles):
        raise ValueError(
            "the NumPy reference rollout handles sphere obstacles only; this scene has "
            f"{len(settings.obstacles) - len(spheres_only)} capsule obstacle(s): compare it on "
            "a scene of spheres, or evaluate capsules with the CasADi rollout"
        )
    nodes = node_positions(model, rot, pos)
    out = []
    for cap in model.capsules:
        a, b = nodes[cap.start], nodes[cap.end]
        ab = b - a
        ab_sq = np.sum(ab * ab, axis=-1)
        spheres = [s for s in model.spheres if s.link == cap.name]
        best: FloatArray | None = None
        for obs in spheres_only:
            z = np.asarray(obs.center, dtype=float)
            # a zero-length capsule is a sphere: λ = 0 instead of 0/0
            lam = (
                np.zeros(ab_sq.shape)
                if cap.start == cap.end
                else np.fmin(np.fmax(np.sum((z - a) * ab, axis=-1) / ab_sq, 0.0), 1.0)
            )
            foot = a + lam[..., None] * ab
            candidates = [np.linalg.norm(z - foot, axis=-1) - cap.radius - obs.radius]
            candidates += [
                np.linalg.norm(z - nodes[s.node], axis=-1) - s.radius - obs.radius for s in spheres
            ]
            for value in candidates:
                best = value if best is None else np.fmin(best, value)
        assert best is not None  # PlanningSettings guarantees at least one obstacle
        out.append(best)
    return np.stack(out, axis=-1)


# --- orientation helpers ------------------------------------------------------------------------
def rpy_matrix(rpy: FloatArray) -> FloatArray:
    """R = Rz(γ)·Ry(β)·Rx(α) for rpy (..., 3) = [α, β, γ] rad, (..., 3, 3)."""
    c, s = np.cos(rpy), np.sin(rpy)
    ca_, sa, cb, sb, cg, sg = c[..., 0], s[..., 0], c[..., 1], s[..., 1], c[..., 2], s[..., 2]
    rows = [
        [cg * cb, cg * sb * sa - sg * ca_, cg * sb * ca_ + sg * sa],
        [sg * cb, sg * sb * sa + cg * ca_, sg * sb * ca_ - cg * sa],
        [-sb, cb * sa, cb * ca_],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def rpy_rate_to_omega(rpy: FloatArray, rpy_rate: FloatArray) -> FloatArray:
    """Base-frame angular velocity ω = E(α, β, γ)·[α̇, β̇, γ̇] (..., 3) rad/s for the RPY
    convention of :func:`rpy_matrix`; rpy (..., 3) rad, rpy_rate (..., 3) rad/s."""
    cb, sb = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cg, sg = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    da, db, dg = rpy_rate[..., 0], rpy_rate[..., 1], rpy_rate[..., 2]
    return np.stack([cg * cb * da - sg * db, sg * cb * da + cg * db, -sb * da + dg], axis=-1)


def _antisymmetric_part(rot_des: FloatArray, rot: FloatArray) -> tuple[FloatArray, FloatArray]:
    """vee(M − Mᵀ) (..., 3) and M itself (..., 3, 3) for M = R_d·Rᵀ."""
    m = np.matmul(rot_des, np.swapaxes(rot, -1, -2))
    vee = np.stack(
        [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]],
        axis=-1,
    )
    return vee, m


def orientation_error(rot_des: FloatArray, rot: FloatArray) -> FloatArray:
    """Small-angle error ½·vee(R_d Rᵀ − R R_dᵀ) (..., 3) rad of rotations (..., 3, 3)."""
    return 0.5 * _antisymmetric_part(rot_des, rot)[0]


def rotation_angle(rot_des: FloatArray, rot: FloatArray) -> FloatArray:
    """Angle (...,) rad of R_d·Rᵀ, by atan2 of its sine and cosine so it is accurate near 0."""
    vee, m = _antisymmetric_part(rot_des, rot)
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    return np.arctan2(0.5 * np.linalg.norm(vee, axis=-1), 0.5 * (trace - 1.0))


# --- trajectory and IK ----------------------------------------------------------------------------
class _CosinePolynomial:
    """The six cosine polynomials of a population (docs/spec.md §3), walked along the grid
    t_n = n·dt.

    X (P, 12) = [T (s), φ (rad)]. With ``phase="recurrence"`` the phase angles θ_j = ω_j t + φ_j
    advance by the exact rotation (cos ω dt, sin ω dt) per step, the scheme of the CasADi
    rollout; with ``"direct"`` cos θ and sin θ are evaluated afresh. The two differ by ~1e-14
    in cos θ, but u = (cos θ − cos φ)/den divides that by den, so when den is small (≈ 1e-3)
    the objectives move by up to ~1e-8 relative: only the recurrence allows a 1e-9 cross-check.
    """

    def __init__(self, settings: PlanningSettings, X: FloatArray, phase: PhaseScheme) -> None:
        if phase not in ("recurrence", "direct"):
            raise ValueError(f"phase={phase!r}; valid: 'recurrence', 'direct'")
        self.phase_scheme = phase
        self.omega = 2.0 * np.pi / X[:, :6]
        self.phase = X[:, 6:]
        self.cos_phase = np.cos(self.phase)
        den = np.cos(self.omega * settings.t_final + self.phase) - self.cos_phase
        eps = settings.denominator_eps
        self.den = np.where(np.abs(den) < eps, np.where(den >= 0, eps, -eps), den)
        self.start = settings.start_pose
        self.delta = settings.goal_pose - settings.start_pose
        self.dt = settings.dt
        self.cos_step, self.sin_step = np.cos(self.omega * self.dt), np.sin(self.omega * self.dt)
        self.step = 0
        self.cos_theta, self.sin_theta = self.cos_phase, np.sin(self.phase)

    def advance(self) -> None:
        """Move from t_n to t_{n+1}."""
        self.step += 1
        if self.phase_scheme == "recurrence":
            c, s = self.cos_theta, self.sin_theta
            self.cos_theta = c * self.cos_step - s * self.sin_step
            self.sin_theta = s * self.cos_step + c * self.sin_step
        else:
            theta = self.omega * (self.step * self.dt) + self.phase
            self.cos_theta, self.sin_theta = np.cos(theta), np.sin(theta)

    def current(self) -> tuple[FloatArray, FloatArray]:
        """Pose x(t_n) (P, 6: m, rad) and rate ẋ(t_n) (P, 6: m/s, rad/s) at the current step."""
        u = (self.cos_theta - self.cos_phase) / self.den
        du = -self.omega * self.sin_theta / self.den
        s = u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
        ds = 30.0 * u**2 * (1.0 - u) ** 2
        return self.start + self.delta * s, self.delta * ds * du


def limit_gradient(model: RobotModel, settings: PlanningSettings, q: FloatArray) -> FloatArray:
    """∂H/∂q of spec Eq. 10 (..., n) at q (..., n) rad clipped to [q_min + m·r, q_max − m·r].

    Clipping keeps the gradient finite and of the right sign when a joint leaves its range.
    """
    lo, hi = model.q_min, model.q_max
    span = hi - lo
    margin = settings.limit_margin * span
    qc = np.fmin(np.fmax(q, lo + margin), hi - margin)
    return span * (2.0 * qc - hi - lo) / ((hi - qc) ** 2 * (qc - lo) ** 2)


def integrate_ik(
    model: RobotModel,
    settings: PlanningSettings,
    X: FloatArray,
    *,
    phase: PhaseScheme = "recurrence",
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Closed-loop damped-least-squares IK integrated by explicit Euler on t_n = n·dt.

    X (P, 12) = [T_1..T_6 (s), φ_1..φ_6 (rad)]. Returns, for n = 0..N:
    q (N + 1, P, n) rad, q̇ (N + 1, P, n) rad/s (evaluated at every grid point, including N)
    and the link clearances (N + 1, P, n_links) m, all at q_n. ``phase`` selects how
    θ_j(t_n) is computed (see :class:`_CosinePolynomial`).
    """
    X = np.asarray(X, dtype=float)
    pop = X.shape[0]
    n = model.n_joints
    n_pts = settings.n_steps + 1
    dt = settings.dt
    path = _CosinePolynomial(settings, X, phase)
    damping_sq = settings.damping**2 * np.eye(6)

    q_hist = np.empty((n_pts, pop, n))
    qd_hist = np.empty((n_pts, pop, n))
    clear_hist = np.empty((n_pts, pop, len(model.capsules)))
    q = np.broadcast_to(settings.q_init, (pop, n)).astype(float)
    for step in range(n_pts):
        rot, pos = frame_poses(model, q)
        jac = tool_jacobian(model, rot, pos)
        pose, rate = path.current()
        rot_des = rpy_matrix(pose[:, 3:])
        err = np.concatenate(
            [pose[:, :3] - pos[:, -1, :], orientation_error(rot_des, rot[:, -1, :, :])], axis=1
        )
        v = np.concatenate([rate[:, :3], rpy_rate_to_omega(pose[:, 3:], rate[:, 3:])], axis=1)
        v = v + settings.kp * err
        null = settings.k_null * limit_gradient(model, settings, q)
        a = np.matmul(jac, np.swapaxes(jac, -1, -2)) + damping_sq
        b = v - _mv(jac, null)
        # A diverged individual must not abort the batched LAPACK call for the others: give it
        # an identity system with a NaN right-hand side so it simply stays NaN.
        bad = ~(np.isfinite(a).all(axis=(1, 2)) & np.isfinite(b).all(axis=1))
        if bad.any():
            a[bad] = np.eye(6)
            b[bad] = np.nan
        y = np.linalg.solve(a, b[:, :, None])[:, :, 0]
        qd = _mtv(jac, y) + null
        q_hist[step], qd_hist[step] = q, qd
        clear_hist[step] = link_clearances(model, settings, rot, pos)
        q = q + dt * qd
        path.advance()
    return q_hist, qd_hist, clear_hist


def finite_differences(qd: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """q̈ (rad/s²) and q⃛ (rad/s³) from q̇ sampled on the grid along axis 0, (N + 1, ...) each.

    Central differences inside; at both ends the second-order one-sided stencils
    (−3, 4, −1)/(2dt) for q̈ and (2, −5, 4, −1)/dt² for q⃛, as in the CasADi rollout.
    """
    qdd = np.empty_like(qd)
    qddd = np.empty_like(qd)
    qdd[1:-1] = (qd[2:] - qd[:-2]) / (2.0 * dt)
    qdd[0] = (-3.0 * qd[0] + 4.0 * qd[1] - qd[2]) / (2.0 * dt)
    qdd[-1] = (3.0 * qd[-1] - 4.0 * qd[-2] + qd[-3]) / (2.0 * dt)
    qddd[1:-1] = (qd[2:] - 2.0 * qd[1:-1] + qd[:-2]) / dt**2
    qddd[0] = (2.0 * qd[0] - 5.0 * qd[1] + 4.0 * qd[2] - qd[3]) / dt**2
    qddd[-1] = (2.0 * qd[-1] - 5.0 * qd[-2] + 4.0 * qd[-3] - qd[-4]) / dt**2
    return qdd, qddd


# --- dynamics -------------------------------------------------------------------------------------
def inverse_dynamics(
    model: RobotModel, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> FloatArray:
    """Joint torques τ (..., n) N·m by recursive Newton–Euler, for q (rad), q̇ (rad/s) and
    q̈ (rad/s²), each (..., n) with any common leading shape.

    Velocities and forces are propagated in the joint frames; gravity enters as an upward
    acceleration of the base, −``model.gravity``.
    """
    q, qd, qdd = np.broadcast_arrays(
        np.asarray(q, float), np.asarray(qd, float), np.asarray(qdd, float)
    )
    batch = q.shape[:-1]
    n = model.n_joints
    local = joint_rotations(model, q)
    axes = _unit_axes(model)
    trans = [np.asarray(j.placement.translation, dtype=float) for j in model.joints]

    omega = np.zeros((*batch, 3))
    domega = np.zeros((*batch, 3))
    accel = np.broadcast_to(-np.asarray(model.gravity, dtype=float), (*batch, 3))
    wrench: list[tuple[FloatArray, FloatArray]] = []
    for i, body in enumerate(model.bodies):
        r_i = local[..., i, :, :]
        # Acceleration of frame i's origin from the parent's motion, then into frame i.
        accel = _mtv(
            r_i, accel + np.cross(domega, trans[i]) + np.cross(omega, np.cross(omega, trans[i]))
        )
        omega_in = _mtv(r_i, omega)
        spin = qd[..., i, None] * axes[i]
        omega = omega_in + spin
        domega = _mtv(r_i, domega) + np.cross(omega_in, spin) + qdd[..., i, None] * axes[i]
        com = np.asarray(body.com, dtype=float)
        inertia = np.asarray(body.inertia, dtype=float)
        accel_com = accel + np.cross(domega, com) + np.cross(omega, np.cross(omega, com))
        force = body.mass * accel_com
        moment = domega @ inertia.T + np.cross(omega, omega @ inertia.T)
        wrench.append((force, moment + np.cross(com, force)))

    tau = np.empty((*batch, n))
    f_child = np.zeros((*batch, 3))
    n_child = np.zeros((*batch, 3))
    for i in reversed(range(n)):
        force, moment = wrench[i]
        if i + 1 < n:
            # Child wrench rotated into frame i and its moment shifted to frame i's origin.
            f_out = _mv(local[..., i + 1, :, :], f_child)
            n_out = _mv(local[..., i + 1, :, :], n_child) + np.cross(trans[i + 1], f_out)
            f_child, n_child = force + f_out, moment + n_out
        else:
            f_child, n_child = force, moment
        tau[..., i] = n_child @ axes[i]
    return tau


def _inverse_dynamics_chunked(
    model: RobotModel, q: FloatArray, qd: FloatArray, qdd: FloatArray
) -> FloatArray:
    """:func:`inverse_dynamics` on (N + 1, P, n) arrays, a block of time rows at a time."""
    rows = max(1, _RNEA_CHUNK // max(1, q.shape[1]))
    tau = np.empty_like(q)
    for start in range(0, q.shape[0], rows):
        block = slice(start, start + rows)
        tau[block] = inverse_dynamics(model, q[block], qd[block], qdd[block])
    return tau


def _excess(values: FloatArray, limits: np.ndarray) -> FloatArray:
    """max over time and the limited joints of |v| / limit − 1, from (N + 1, P, n) -> (P,)."""
    limited = np.isfinite(limits)
    if not limited.any():
        return np.full(values.shape[1], -1.0)
    ratio = np.abs(values[..., limited]) / limits[limited]
    return np.fmax.reduce(ratio, axis=(0, 2)) - 1.0


# --- the rollout ----------------------------------------------------------------------------------
def numpy_rollout(
    model: RobotModel,
    settings: PlanningSettings,
    X: np.ndarray,
    *,
    phase: PhaseScheme = "recurrence",
) -> tuple[np.ndarray, np.ndarray]:
    """X (P, 12) = [T_1..T_6 (s), φ_1..φ_6 (rad)] -> F (P, 3), G (P, m)

    F = [f1 (rad/s), f2 (rad/s³), f3 (W² s)] and G = [g1 (m), g2 (rad), g3 (m)], plus g4 (speed)
    and g5 (torque) for a robot with actuator limits (m = 5), exactly as documented in
    :mod:`problems.planning.rollout` (G ≤ 0 is feasible). Diverged individuals
    come out non-finite or huge rather than raising; no floating-point warnings are emitted.
    ``phase="direct"`` evaluates cos θ_j(t_n) afresh instead of by the CasADi rollout's rotation
    recurrence (ill-conditioned rows then differ by up to ~1e-8 relative).
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    if X.ndim != 2 or X.shape[1] != 12:
        raise ValueError(f"X must have shape (P, 12), got {X.shape}")
    dt = settings.dt
    n_pts = settings.n_steps + 1
    with np.errstate(all="ignore"):
        q, qd, clear = integrate_ik(model, settings, X, phase=phase)
        qdd, qddd = finite_differences(qd, dt)
        tau = _inverse_dynamics_chunked(model, q, qd, qdd)

        # ca.mmin/mmax are NaN-dropping minima like np.fmin; keep that for diverged rows.
        d_min = np.fmin.reduce(clear.reshape(n_pts, X.shape[0], -1), axis=(0, 2))
        obt = np.where(d_min > 0, -settings.penalty_scale_clear * d_min, settings.penalty_collision)
        f1 = np.abs(qd).sum(axis=2).mean(axis=0) + obt
        f2 = np.abs(qddd).sum(axis=2).mean(axis=0)
        power_sq = ((qd * tau) ** 2).sum(axis=2)
        f3 = dt * (power_sq.sum(axis=0) - 0.5 * (power_sq[0] + power_sq[-1]))

        excursion = np.fmax(np.fmax(q - model.q_max, model.q_min - q), 0.0)
        g2 = np.fmax.reduce(excursion, axis=(0, 2))
        rot, pos = frame_poses(model, q[-1])
        goal = settings.goal_pose
        pos_err = np.linalg.norm(pos[:, -1, :] - goal[:3], axis=1)
        ang_err = rotation_angle(rpy_matrix(goal[3:]), rot[:, -1, :, :])
        tol_ang = np.deg2rad(settings.tol_orientation_deg)
        g3 = np.fmax(
            pos_err - settings.tol_position,
            (settings.tol_position / tol_ang) * (ang_err - tol_ang),
        )
        columns = [-d_min, g2, g3]
        if model.has_actuator_limits:
            columns += [_excess(qd, model.velocity_max), _excess(tau, model.effort_max)]
    F = np.stack([f1, f2, f3], axis=1)
    G = np.stack(columns, axis=1)
    return F, G
