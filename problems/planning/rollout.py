"""The rollout of one decision vector as CasADi graphs: trajectory → IK → clearance → costs.

This module assembles the whole rollout over the grid (docs/spec.md §3–§6), with
N = ``settings.n_steps`` and grid t_n = n·dt, from the SX functions of two others:
:mod:`problems.planning.point` (what one grid point computes: trajectory constants and target,
IK with the null-space term, clearances, per-sample costs, final-pose error) and
:mod:`problems.planning.step` (one step of the time loop: the stencils, the state layout, the
fold body). Here, in MX: the trajectory constants once per rollout, a prologue of the IK at
t_0..t_3 and the costs of sample 0, the ``fold`` of the step function over m = 2..N, an
epilogue with sample N and the final-pose error, and the objectives, constraints and trace
histories. The scene (obstacles, start and goal pose, q_init) is either a run-time parameter
vector appended to ξ (:class:`~problems.planning.scene.SceneLayout`, what the problems
evaluate) or baked in as constants (the reference and the speed baseline); see
:func:`build_rollout`.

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

The rollout's interface (``__all__``) is defined here and imported from here:
:data:`N_VAR`, :data:`N_OBJ`, the constraint labels, :data:`TRACE_OUTPUTS`,
:class:`Rollout` and :func:`build_rollout`. Nothing of :mod:`~problems.planning.point` or
:mod:`~problems.planning.step` is re-exported: the few importers of their functions
(``step_operations`` for ``bench perf``, the trajectory tests) import them from there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..robot.model import RobotModel
from .point import final_pose_error, ik_point, sample_costs, trajectory_constants
from .scene import SceneLayout
from .settings import PlanningSettings
from .step import StateLayout, advance_phase, fold_body, one_sided

__all__ = [
    "ACTUATOR_CONSTRAINTS",
    "CONSTRAINTS",
    "N_OBJ",
    "N_VAR",
    "TRACE_OUTPUTS",
    "Rollout",
    "build_rollout",
    "constraint_names",
]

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
    :func:`~problems.planning.point.ik_point`; ``costs``: see
    :func:`~problems.planning.point.sample_costs`; ``final``: q (n) → position error (m), angle
    error (rad); ``body``: one step of the time loop over the state ``layout``
    (:mod:`problems.planning.step`).
    """

    constants: ca.Function
    ik: ca.Function
    costs: ca.Function
    final: ca.Function
    layout: StateLayout
    body: ca.Function


def _step_functions(
    model: RobotModel, settings: PlanningSettings, trace: bool, scene: SceneLayout | None
) -> _StepFunctions:
    """The SX stages of the rollout of ``model`` under ``settings`` (the scene as parameters
    of ``scene``'s layout, or as the settings' constants)."""
    xi = ca.SX.sym("xi", N_VAR)
    constants = ca.Function("trajectory_constants", [xi], list(trajectory_constants(settings, xi)))
    ik = ik_point(model, settings, trace, scene)
    costs = sample_costs(model, trace)
    final = final_pose_error(model, settings, parametric=scene is not None)
    fold_scene = 0 if scene is None else scene.fold_size
    # the constant graph keeps its layout (its source must not change), the trace its mapaccum
    ends = scene is None or trace
    layout = StateLayout(model.n_joints, model.has_actuator_limits, fold_scene, ends)
    body = fold_body(model, settings, layout, ik, costs, trace)
    return _StepFunctions(constants, ik, costs, final, layout, body)


@dataclass(frozen=True)
class _Prologue:
    """The IK at grid points t_0..t_3 (MX), listed by grid point.

    ``q``, ``qd``, ``cos_q``, ``sin_q``: n×1 each (rad, rad/s); ``clearance``: n_links×1 (m);
    ``poses``: the four trace poses of :func:`~problems.planning.point.ik_point` (empty without
    ``trace``); ``cos_theta2``, ``sin_theta2``: the phase state at t_2 (6×1 each), where the
    fold starts.
    """

    q: list[Any]
    qd: list[Any]
    cos_q: list[Any]
    sin_q: list[Any]
    clearance: list[Any]
    poses: list[Any]
    cos_theta2: Any
    sin_theta2: Any


def _prologue(
    ik: ca.Function, settings: PlanningSettings, consts: Any, phase0: Any, scene: _SceneInputs
) -> _Prologue:
    """Grid points 0..3 by the same IK function (calls, not copies, in the C code): the t_0
    stencil needs q̇_0..q̇_3, and the fold takes over at t_2 with q_1, q̇_0, q̇_1 behind it."""
    dt = settings.dt
    c_step, s_step = consts[0, :].T, consts[1, :].T
    q_pts, qd_pts, cq_pts, sq_pts, clears, poses = [], [], [], [], [], []
    q = scene.q_init
    cos_t, sin_t = phase0[:6], phase0[6:]
    for m in range(4):
        out = ik(q, cos_t, sin_t, consts, *scene.fold)
        q_pts.append(q)
        qd_pts.append(out[0])
        cq_pts.append(out[1])
        sq_pts.append(out[2])
        clears.append(out[3])
        poses.append(out[4:8])
        if m == 1:
            # the same value as the loop's next phase, but a node of its own: sharing it would
            # change the generated C source and with it every compiled cache key
            cos2, sin2 = advance_phase(cos_t, sin_t, c_step, s_step)
        q = q + dt * out[0]
        cos_t, sin_t = advance_phase(cos_t, sin_t, c_step, s_step)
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
    qdd, qddd = one_sided(pro.qd[0], pro.qd[1], pro.qd[2], pro.qd[3], dt, sign=1.0)
    return _EndSample(qdd, qddd, costs(pro.q[0], pro.cos_q[0], pro.sin_q[0], pro.qd[0], qdd, qddd))


def _final_sample(costs: ca.Function, s: dict[str, Any], dt: float) -> _EndSample:
    """Sample N with the t_f stencil (neighbours earlier in time) on the fold's last state."""
    qdd, qddd = one_sided(s["qd1"], s["qd2"], s["qd3"], s["qd4"], dt, sign=-1.0)
    cost = costs(s["q_prev"], s["cos_prev"], s["sin_prev"], s["qd1"], qdd, qddd)
    return _EndSample(qdd, qddd, cost)


def _initial_state(
    layout: StateLayout, pro: _Prologue, start: _EndSample, consts: Any, scene: _SceneInputs
) -> Any:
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
    if scene.fold:
        parts["scene"] = scene.fold[0]
    return layout.join({k: v for k, v in parts.items() if k in layout.slices})


def _time_loop(
    body: ca.Function, layout: StateLayout, init: Any, n_iter: int, trace: bool
) -> tuple[dict[str, Any], list[Any]]:
    """Run ``body`` for ``n_iter`` steps from ``init``: the last state (split by ``layout``),
    and with ``trace`` the per-step outputs of ``mapaccum`` (each k × n_iter; empty without).

    A layout without q̇_{m-3}, q̇_{m-4} folds ``n_iter − 2`` steps and calls ``body`` twice
    more, taking them from those states: the same operations on the same numbers."""
    if trace:
        loop = body.mapaccum("time_loop", n_iter)(init)
        return layout.split(loop[0][:, n_iter - 1]), loop
    if "qd3" in layout.slices:
        return layout.split(body.fold(n_iter)(init)), []
    before = layout.split(body.fold(n_iter - 2)(init))  # q̇_{N-2}, q̇_{N-3} in qd1, qd2
    middle = layout.split(body(layout.join(before)))
    last = layout.split(body(layout.join(middle)))
    return last | {"qd3": middle["qd2"], "qd4": before["qd2"]}, []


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


def _final_pose_constraint(
    settings: PlanningSettings, final: ca.Function, q_final: Any, scene: _SceneInputs
) -> Any:
    """g3 (m): the position error beyond tol_p, or the orientation error beyond tol_θ scaled to
    metres, whichever is larger, at the joint angles ``q_final`` (n×1) of t_f."""
    pos_err, ang_err = final(q_final, *scene.goal)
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


@dataclass(frozen=True)
class _SceneInputs:
    """The scene as the MX graph takes it: ``q_init`` (n×1), ``fold`` (the extra IK input:
    empty, or ``[scene.fold_size × 1]``) and ``goal`` (the extra inputs of the final-pose error:
    empty, or ``[position 3×1, rotation 3×3]``)."""

    q_init: Any
    fold: list[Any]
    goal: list[Any]

    @classmethod
    def constant(cls, settings: PlanningSettings) -> _SceneInputs:
        return cls(ca.MX(ca.DM(settings.q_init)), [], [])

    @classmethod
    def parameters(cls, scene: SceneLayout, p: Any) -> _SceneInputs:
        parts = scene.split(p)
        rotation = ca.reshape(parts["goal_rotation"], 3, 3)
        return cls(parts["q_init"], [p[: scene.fold_size]], [parts["goal_position"], rotation])


def build_rollout(
    model: RobotModel,
    settings: PlanningSettings,
    trace: bool = False,
    scene: SceneLayout | None = None,
) -> Rollout:
    """The whole rollout of one decision vector ξ = [T_1..T_6 (s), φ_1..φ_6 (rad)] as an MX
    Function. With ``trace`` it also returns the arrays of :data:`TRACE_OUTPUTS`, each
    (k × (N+1)) with k = 7 for joint quantities, 3 for poses and n_links for clearances.

    Without ``scene`` the obstacles, start and goal pose and q_init of ``settings`` are
    constants of the graph (and of its generated source) and the input is ``xi`` (12×1). With a
    :class:`~problems.planning.scene.SceneLayout` they are run-time parameters: the input is
    ``xp = [ξ; p]`` (12 + ``scene.size``) with p = ``scene.values(settings)``, and one compiled
    function serves every scene of the layout's signature (same F and G bits as the constant
    graph of the same scene: tested).

    Structure: a prologue evaluates the IK at t_0..t_3 (the t_0 stencil needs q̇_0..q̇_3) and
    the costs of sample 0; a ``fold`` (``mapaccum`` with ``trace``) of the SX step function runs
    m = 2..N, each step adding the costs of sample m − 1; an epilogue adds sample N with the
    t_f stencil and the final-pose error. Only running sums cross the loop, so the compiled
    rollout needs a few hundred bytes of state whatever N is.
    """
    fns = _step_functions(model, settings, trace, scene)
    if scene is None:
        arg = xi = ca.MX.sym("xi", N_VAR)
        inputs = _SceneInputs.constant(settings)
    else:
        arg = ca.MX.sym("xp", N_VAR + scene.size)
        xi = arg[:N_VAR]
        inputs = _SceneInputs.parameters(scene, arg[N_VAR:])
    consts, phase0 = fns.constants(xi)
    pro = _prologue(fns.ik, settings, consts, phase0, inputs)
    start = _start_sample(fns.costs, pro, settings.dt)
    init = _initial_state(fns.layout, pro, start, consts, inputs)
    s, loop = _time_loop(fns.body, fns.layout, init, settings.n_steps - 1, trace)  # m = 2..N
    end = _final_sample(fns.costs, s, settings.dt)
    f = _objectives(settings, s, start.cost, end.cost)
    g3 = _final_pose_constraint(settings, fns.final, s["q_prev"], inputs)
    g = _constraints(s, end.cost, g3, model.has_actuator_limits)
    outs, names = [f, g], ["F", "G"]
    if trace:
        outs += _trace_histories(fns.body, loop, pro, start, end)
        names += list(TRACE_OUTPUTS)
    name = "xi" if scene is None else "xp"
    return Rollout(ca.Function("rollout", [arg], outs, [name], names), trace)
