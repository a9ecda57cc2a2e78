"""Forward kinematics, collision nodes and the geometric Jacobian as CasADi SX expressions.

Everything is built from a :class:`~problems.robot.model.RobotModel`; no geometry constant lives
here. Rotations are 3×3 SX matrices and positions 3×1 SX vectors, all in the base frame (m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

import casadi as ca
import numpy as np

from .model import RobotModel
from .trig import SinCos, libm_sincos

#: Symbolic (SX) in the graphs, numeric (DM) for checks outside them: same code for both.
CasadiMatrix = TypeVar("CasadiMatrix", ca.SX, ca.DM)


def axis_rotation(axis: tuple[float, float, float], cos_a: ca.SX, sin_a: ca.SX) -> ca.SX:
    """Rotation about the unit ``axis`` by the angle whose cosine and sine are given (Rodrigues),
    3×3 SX. With a coordinate axis most entries are exact zeros and ones, which SX folds away."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return ca.SX(np.eye(3)) + sin_a * ca.SX(skew) + (1 - cos_a) * ca.SX(skew @ skew)


def local_rotations(model: RobotModel, cos_q: ca.SX, sin_q: ca.SX) -> list[ca.SX]:
    """Rotation of frame ``i`` relative to frame ``i-1`` (3×3 SX each, ``i = 1..n``), from the
    cosines and sines of the joint angles (n×1 each), so callers can share one set of them."""
    return [
        ca.SX(np.asarray(joint.placement.rotation)) @ axis_rotation(joint.axis, cos_q[i], sin_q[i])
        for i, joint in enumerate(model.joints)
    ]


@dataclass(frozen=True)
class Frames:
    """Poses of every frame for one configuration.

    ``rotations[i]`` (3×3) and ``positions[i]`` (3×1, m) of frame ``i`` in the base frame, for
    ``i = 0`` (base), ``1..n`` (joint frames) and ``n + 1`` (tool frame).
    """

    rotations: tuple[ca.SX, ...]
    positions: tuple[ca.SX, ...]

    @property
    def tool_rotation(self) -> ca.SX:
        return self.rotations[-1]

    @property
    def tool_position(self) -> ca.SX:
        return self.positions[-1]


def chain_frames(model: RobotModel, rotations: list[ca.SX]) -> Frames:
    """Compose the local rotations of :func:`local_rotations` with the joint placements."""
    rot = ca.SX.eye(3)
    pos = ca.SX.zeros(3, 1)
    rots = [rot]
    positions = [pos]
    for joint, local in zip(model.joints, rotations, strict=True):
        pos = pos + rot @ ca.SX(np.asarray(joint.placement.translation))
        rot = rot @ local
        rots.append(rot)
        positions.append(pos)
    positions.append(pos + rot @ ca.SX(np.asarray(model.tool.translation)))
    rots.append(rot @ ca.SX(np.asarray(model.tool.rotation)))
    return Frames(tuple(rots), tuple(positions))


def forward_kinematics(model: RobotModel, q: ca.SX, sincos: SinCos = libm_sincos) -> Frames:
    """Poses of all frames for joint angles ``q`` (n×1 SX, rad). ``sincos`` maps q to
    ``(cos q, sin q)``, e.g. ``problems.robot.trig.sincos_for(settings.numerics)``; default
    ``ca.cos``/``ca.sin``."""
    return chain_frames(model, local_rotations(model, *sincos(q)))


def node_positions(model: RobotModel, frames: Frames) -> dict[str, ca.SX]:
    """Base-frame position (3×1 SX, m) of every collision node, by name."""
    out: dict[str, ca.SX] = {}
    for node in model.nodes:
        offset = np.asarray(node.offset, dtype=float)
        if np.any(offset):
            out[node.name] = frames.positions[node.frame] + frames.rotations[node.frame] @ offset
        else:
            out[node.name] = frames.positions[node.frame]
    return out


def geometric_jacobian(model: RobotModel, frames: Frames) -> ca.SX:
    """6×n Jacobian of the tool frame: rows 0–2 linear velocity of its origin, rows 3–5 angular
    velocity, both in the base frame; column ``i`` is joint ``i``'s contribution per rad/s."""
    p_tool = frames.tool_position
    cols = []
    for i, joint in enumerate(model.joints):
        z = frames.rotations[i + 1] @ np.asarray(joint.axis, dtype=float)
        cols.append(ca.vertcat(ca.cross(z, p_tool - frames.positions[i + 1]), z))
    return ca.horzcat(*cols)


def kinematics_function(model: RobotModel) -> ca.Function:
    """``q (n) -> (R (3×3(n+2)), p (3×(n+2)), J (6×n))``: every frame's rotation side by side,
    every frame's origin as a column, and the tool Jacobian. For tests and analysis."""
    q = ca.SX.sym("q", model.n_joints)
    frames = forward_kinematics(model, q)
    jac = geometric_jacobian(model, frames)
    return ca.Function(
        "kinematics",
        [q],
        [ca.horzcat(*frames.rotations), ca.horzcat(*frames.positions), jac],
        ["q"],
        ["R", "p", "J"],
    )


def rpy_to_matrix(
    rpy: CasadiMatrix, cos_rpy: CasadiMatrix | None = None, sin_rpy: CasadiMatrix | None = None
) -> CasadiMatrix:
    """R = Rz(γ)·Ry(β)·Rx(α) for ``rpy = [α, β, γ]`` (rad), 3×3; pass the cosines and sines
    if they are already computed."""
    c = ca.cos(rpy) if cos_rpy is None else cos_rpy
    s = ca.sin(rpy) if sin_rpy is None else sin_rpy
    ca_, sa, cb, sb, cg, sg = c[0], s[0], c[1], s[1], c[2], s[2]
    return ca.vertcat(
        ca.horzcat(cg * cb, cg * sb * sa - sg * ca_, cg * sb * ca_ + sg * sa),
        ca.horzcat(sg * cb, sg * sb * sa + cg * ca_, sg * sb * ca_ - cg * sa),
        ca.horzcat(-sb, cb * sa, cb * ca_),
    )


def rpy_rate_matrix(cos_rpy: ca.SX, sin_rpy: ca.SX) -> ca.SX:
    """E(α, β, γ) with ω = E·[α̇, β̇, γ̇] (base frame) for R = Rz(γ)Ry(β)Rx(α), 3×3, from the
    cosines and sines of [α, β, γ]."""
    cb, sb, cg, sg = cos_rpy[1], sin_rpy[1], cos_rpy[2], sin_rpy[2]
    return ca.vertcat(
        ca.horzcat(cg * cb, -sg, 0),
        ca.horzcat(sg * cb, cg, 0),
        ca.horzcat(-sb, 0, 1),
    )


def matrix_to_rpy(rot: CasadiMatrix) -> CasadiMatrix:
    """Inverse of :func:`rpy_to_matrix` with β ∈ [−π/2, π/2] (3×1, rad)."""
    beta = ca.atan2(-rot[2, 0], ca.sqrt(rot[0, 0] ** 2 + rot[1, 0] ** 2))
    alpha = ca.atan2(rot[2, 1], rot[2, 2])
    gamma = ca.atan2(rot[1, 0], rot[0, 0])
    return ca.vertcat(alpha, beta, gamma)
