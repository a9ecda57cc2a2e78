"""One step of the rollout's time loop: the finite-difference stencils, the layout of the state
that crosses the loop, and the fold body (SX), docs/spec.md §6.

:func:`fold_body` (per step m): :func:`~problems.planning.point.ik_point` at q_m, then
:func:`~problems.planning.point.sample_costs` of sample m − 1 with central differences
q̈ = (q̇_m − q̇_{m−2})/2dt, q⃛ = (q̇_m − 2q̇_{m−1} + q̇_{m−2})/dt², running sums, minimum
clearance and maximum excursion, and the explicit-Euler step q_{m+1} = q_m + dt·q̇_m; the phase
angles advance by the exact per-step rotation of :func:`advance_phase`. The time loop is a
CasADi ``fold`` over m = 2..N (never unrolled), built in :mod:`problems.planning.rollout`.
Samples 0 and N use the second-order one-sided stencils q̈ = ±(−3q̇_0 + 4q̇_1 − q̇_2)/2dt,
q⃛ = (2q̇_0 − 5q̇_1 + 4q̇_2 − q̇_3)/dt² (indices counted inward, :func:`one_sided`) in a short
prologue and epilogue; the spec's calibration used central differences inside and did not
state its ends.

:class:`StateLayout` names the slices of the fold's state vector: only running sums, minima and
maxima, the last few q̇ the stencils need and the per-rollout constants cross the loop, so the
compiled rollout needs a few hundred bytes of state whatever N is.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..robot.model import RobotModel
from .settings import PlanningSettings


# Finite-difference stencils on q̇ (O(dt²)): central inside, one-sided second order at the ends.
def _central(qd_next: Any, qd_mid: Any, qd_prev: Any, dt: float) -> tuple[Any, Any]:
    return (qd_next - qd_prev) / (2 * dt), (qd_next - 2 * qd_mid + qd_prev) / dt**2


def one_sided(qd0: Any, qd1: Any, qd2: Any, qd3: Any, dt: float, sign: float) -> tuple[Any, Any]:
    """At an end point 0 with neighbours 1, 2, 3 inward; ``sign`` −1 when the neighbours lie
    earlier in time (the t_f end), which flips the first derivative only."""
    qdd = sign * (-3 * qd0 + 4 * qd1 - qd2) / (2 * dt)
    qddd = (2 * qd0 - 5 * qd1 + 4 * qd2 - qd3) / dt**2
    return qdd, qddd


def advance_phase(cos_t: Any, sin_t: Any, c_step: Any, s_step: Any) -> tuple[Any, Any]:
    """cos, sin of θ + ω·dt from those of θ (each 6×1) by the exact per-step rotation."""
    return cos_t * c_step - sin_t * s_step, sin_t * c_step + cos_t * s_step


def named_slices(sizes: list[tuple[str, int]]) -> tuple[dict[str, slice], int]:
    """Consecutive slices of a vector for ``(name, size)`` parts in order, and its length."""
    slices: dict[str, slice] = {}
    start = 0
    for name, size in sizes:
        slices[name] = slice(start, start + size)
        start += size
    return slices, start


class StateLayout:
    """Layout of the fold's state vector (all SX/MX columns); ``scene`` > 0 adds the scene
    parameters of a parametric rollout, ``ends=False`` leaves out q̇_{m-3}, q̇_{m-4}."""

    def __init__(self, n: int, actuator: bool = False, scene: int = 0, ends: bool = True) -> None:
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
        if scene:
            # the scene parameters one step needs (SceneLayout.fold_size), for the same reason
            sizes.append(("scene", scene))
        if not ends:
            # every value of the state costs time in each step (the fold's nested loops pass it
            # on): without them the t_f stencil takes q̇_{N-2}, q̇_{N-3} from the states of two
            # last steps run outside the fold (rollout._time_loop)
            sizes = [(name, size) for name, size in sizes if name not in ("qd3", "qd4")]
        self.slices, self.size = named_slices(sizes)

    def split(self, x: Any) -> dict[str, Any]:
        return {k: x[s] for k, s in self.slices.items()}

    def join(self, parts: dict[str, Any]) -> Any:
        cat = ca.vertcat
        return cat(*(parts[k] for k in self.slices))


def fold_body(
    model: RobotModel,
    settings: PlanningSettings,
    state: StateLayout,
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
    scene = [s["scene"]] if "scene" in state.slices else []
    ik_out = ik(s["q"], s["cos_theta"], s["sin_theta"], consts, *scene)
    qd, cos_q, sin_q, clear = ik_out[:4]
    qdd, qddd = _central(qd, s["qd1"], s["qd2"], dt)
    cost = costs(s["q_prev"], s["cos_prev"], s["sin_prev"], s["qd1"], qdd, qddd)
    cos_next, sin_next = advance_phase(
        s["cos_theta"], s["sin_theta"], consts[0, :].T, consts[1, :].T
    )
    nxt = {
        "q": s["q"] + dt * qd,
        "cos_theta": cos_next,
        "sin_theta": sin_next,
        "q_prev": s["q"],
        "cos_prev": cos_q,
        "sin_prev": sin_q,
        "qd1": qd,
        "qd2": s["qd1"],
        "sums": s["sums"] + ca.vertcat(cost[0], cost[1], cost[2]),
        "d_min": ca.fmin(s["d_min"], ca.mmin(clear)),
        "excursion": ca.fmax(s["excursion"], cost[3]),
        "consts": s["consts"],
    }
    if "qd3" in state.slices:
        nxt["qd3"], nxt["qd4"] = s["qd2"], s["qd3"]
    if "actuator" in state.slices:
        nxt["actuator"] = ca.fmax(s["actuator"], ca.vertcat(cost[4], cost[5]))
    if scene:
        nxt["scene"] = s["scene"]
    outs = [state.join(nxt)]
    names = ["next_state"]
    if trace:
        # per step: quantities at t_m, then the derivatives and torque of sample m − 1
        outs += [s["q"], qd, clear, *ik_out[4:8], qdd, qddd, cost[-1]]
        names += ["q", "qd", "clearance", "ee_position", "ee_rpy", "target_position",
                  "target_rpy", "qdd_prev", "qddd_prev", "tau_prev"]  # fmt: skip
    return ca.Function("fold_body", [x], outs, ["state"], names)
