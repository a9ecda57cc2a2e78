"""An arm read by our URDF loader, checked against Pinocchio's own reading of the same file.

:func:`check_urdf` loads the chain with :func:`~problems.robot.urdf.load_urdf_with_fits`, builds
Pinocchio's model of the same file (the joints off the chain locked where the loader locks
them), and compares, over random states within the joint limits, every joint frame's position
and rotation, the tool frame, the tool Jacobian and the RNEA torques, each as the largest
``‖ours − theirs‖ / ‖theirs‖``. It needs Pinocchio (``pip install pin``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .model import RobotModel
from .urdf import ElementFit, URDFError, load_urdf_with_fits

#: the largest relative disagreement :func:`check_urdf` accepts
TOLERANCE = 1e-9


@dataclass(frozen=True)
class ArmCheck:
    """The figures of one check: the arm, its fits, the number of states and the largest
    relative error of the joint frames, the tool frame, the Jacobian and the torques."""

    robot: RobotModel
    fits: tuple[ElementFit, ...]
    states: int
    errors: Mapping[str, float]

    @property
    def passed(self) -> bool:
        return all(v <= TOLERANCE for v in self.errors.values())

    def lines(self) -> list[str]:
        r = self.robot
        out = [
            f"{r.name}: {r.n_joints} joints ({', '.join(j.name for j in r.joints)}), "
            f"{len(r.capsules)} capsules",
            f"source: {r.source}",
            f"against Pinocchio, {self.states} random states (largest ‖ours − theirs‖ / ‖theirs‖, "
            f"tolerance {TOLERANCE:g}):",
        ]
        out += [
            f"  {k:14s} {v:.2e}  {'ok' if v <= TOLERANCE else 'FAILS'}"
            for k, v in self.errors.items()
        ]
        if self.fits:
            out.append("capsules fitted to the collision elements:")
            out.append(
                "  link                     element  kind      capsules  volume/hull  margin (m)"
            )
            for f in self.fits:
                out.append(
                    f"  {f.link:24s} {f.element:7d}  {f.kind:8s}  {len(f.fit.capsules):8d}  "
                    f"{f.fit.ratio:11.2f}  {f.fit.margin:10.4f}"
                )
        out.append("passed" if self.passed else "FAILED: the model disagrees with Pinocchio")
        return out


def check_urdf(
    path: str | Path,
    tip: str,
    *,
    base: str | None = None,
    states: int = 50,
    seed: int = 0,
    **options: Any,
) -> ArmCheck:
    """Load ``path``'s chain to ``tip`` (``options``: :func:`load_urdf_with_fits`'s) and
    compare it with Pinocchio over ``states`` random states."""
    try:
        import pinocchio as pin
    except ImportError:
        raise URDFError("bench arm check needs Pinocchio: pip install pin") from None
    from .dynamics import dynamics_function
    from .kinematics import kinematics_function

    robot, fits = load_urdf_with_fits(path, tip, base_link=base, **options)
    model, tool, base_frame = _pinocchio_model(pin, Path(path), robot, tip, base)
    data = model.createData()
    kin, rnea = kinematics_function(robot), dynamics_function(robot)
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.q_min, -math.pi), np.minimum(robot.q_max, math.pi)
    worst = dict.fromkeys(("joint frames", "tool frame", "Jacobian", "RNEA torques"), 0.0)
    for _ in range(states):
        q = rng.uniform(lo, hi)
        qd, qdd = rng.normal(size=robot.n_joints), rng.normal(size=robot.n_joints)
        rot, pos, jac = (np.array(v) for v in kin(q))
        qp = _configuration(model, q)
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        # ours are in the base link's frame, Pinocchio's in the root's: bring theirs over
        r_b, p_b = data.oMf[base_frame].rotation, data.oMf[base_frame].translation
        for i in range(1, robot.n_joints + 1):
            frame = data.oMi[i]
            worst["joint frames"] = max(
                worst["joint frames"],
                _relative(pos[:, i], r_b.T @ (frame.translation - p_b)),
                _relative(rot[:, 3 * i : 3 * i + 3], r_b.T @ frame.rotation),
            )
        worst["tool frame"] = max(
            worst["tool frame"],
            _relative(pos[:, -1], r_b.T @ (data.oMf[tool].translation - p_b)),
            _relative(rot[:, -3:], r_b.T @ data.oMf[tool].rotation),
        )
        theirs = pin.computeFrameJacobian(model, data, qp, tool, pin.LOCAL_WORLD_ALIGNED)
        theirs = np.vstack([r_b.T @ theirs[:3], r_b.T @ theirs[3:]])
        worst["Jacobian"] = max(worst["Jacobian"], _relative(jac, theirs))
        torque = np.array(rnea(q, qd, qdd)).ravel()
        expected = pin.rnea(model, data, qp, qd, qdd)
        worst["RNEA torques"] = max(worst["RNEA torques"], _relative(torque, expected))
    return ArmCheck(robot, fits, states, worst)


def _pinocchio_model(
    pin: Any, path: Path, robot: RobotModel, tip: str, base: str | None
) -> tuple[Any, int, int]:
    """Pinocchio's model of the file (the joints off the chain locked), the tool frame's id,
    the base link's frame id, with gravity as ours: the arm's, turned from its base frame into
    the root's."""
    full = pin.buildModelFromUrdf(str(path))
    ours = {j.name for j in robot.joints}
    off = [jid for jid in range(1, full.njoints) if full.names[jid] not in ours]
    q_ref = pin.neutral(full)
    for jid in off:  # held where the loader holds them: 0, clipped into the limits
        i = full.joints[jid].idx_q
        q_ref[i] = np.clip(0.0, full.lowerPositionLimit[i], full.upperPositionLimit[i])
    model = pin.buildReducedModel(full, off, q_ref) if off else full
    base_frame = model.getFrameId(base) if base is not None else 0
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    turn = data.oMf[base_frame].rotation
    model.gravity = pin.Motion(turn @ np.asarray(robot.gravity), np.zeros(3))
    return model, model.getFrameId(tip), base_frame


def _configuration(model: Any, q: np.ndarray) -> np.ndarray:
    """Joint angles as Pinocchio's configuration (a continuous joint is cos, sin)."""
    out: list[float] = []
    for jid in range(1, model.njoints):
        angle = float(q[jid - 1])
        out += [math.cos(angle), math.sin(angle)] if model.joints[jid].nq == 2 else [angle]
    return np.array(out)


def _relative(ours: np.ndarray, theirs: np.ndarray) -> float:
    return float(np.linalg.norm(ours - theirs) / max(float(np.linalg.norm(theirs)), 1e-12))
