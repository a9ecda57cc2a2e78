"""The registered arms (problems.robot.registry): every serial arm of example-robot-data is one,
and each agrees with Pinocchio's own reading of the same URDF: every joint frame, the tool
frame, the tool Jacobian and the RNEA torques, within 1e-9 of each vector's norm."""

from __future__ import annotations

import logging
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from problems.robot import registry
from problems.robot.arms import example_robot_data_file
from problems.robot.dynamics import dynamics_function
from problems.robot.kinematics import kinematics_function

URDF_ARMS = [n for n in registry.names() if registry.describe(n).urdf]


def _robots_folder() -> Path:
    return example_robot_data_file("robots/xarm_description/urdf/xarm7.urdf").parents[2]


def _serial_arms() -> dict[str, tuple[str, str]]:
    """Every URDF of example-robot-data whose longest root-to-leaf chain has 6 or 7 revolute or
    continuous joints, with at most two movable joints off it: stem -> (relative path, leaf)."""
    found = {}
    logging.disable(logging.WARNING)  # yourdfpy warns about the files it reads leniently
    try:
        for path in sorted(_robots_folder().rglob("*.urdf")):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False,
                                              build_collision_scene_graph=False, load_collision_meshes=False)  # fmt: skip
            except Exception:  # files yourdfpy cannot read are not arms we can offer
                continue
            parent = {j.child: j for j in urdf.robot.joints}
            has_child = {j.parent for j in urdf.robot.joints}
            best: tuple[str, list] | None = None
            for leaf in (link.name for link in urdf.robot.links if link.name not in has_child):
                chain, link = [], leaf
                while link in parent:
                    chain.append(parent[link])
                    link = parent[link].parent
                turning = [j for j in chain if j.type in ("revolute", "continuous")]
                if best is None or len(turning) > len(best[1]):
                    best = (leaf, turning)
            movable = sum(j.type != "fixed" for j in urdf.robot.joints)
            if best and 6 <= len(best[1]) <= 7 and movable - len(best[1]) <= 2:
                found[path.stem] = (str(path.relative_to(_robots_folder())), best[0])
    finally:
        logging.disable(logging.NOTSET)
    return found


def test_every_serial_arm_of_example_robot_data_is_registered_with_its_tool_link() -> None:
    found = _serial_arms()
    assert len(found) >= 15
    registered = {n: (registry.describe(n).urdf, registry.describe(n).tip) for n in URDF_ARMS}
    assert registered == found
    assert "paper" in registry.names()


def _pinocchio(name: str) -> tuple[pin.Model, int]:
    """Pinocchio's model of the arm's URDF, the joints off the chain locked as ours are."""
    entry = registry.describe(name)
    path = str(example_robot_data_file(f"robots/{entry.urdf}"))
    full = pin.buildModelFromUrdf(path)
    ours = {j.name for j in registry.arm(name).joints}
    off = [jid for jid in range(1, full.njoints) if full.names[jid] not in ours]
    q_ref = pin.neutral(full)
    for jid in off:  # 0 clipped into the limits, as the loader locks them
        i = full.joints[jid].idx_q
        q_ref[i] = np.clip(0.0, full.lowerPositionLimit[i], full.upperPositionLimit[i])
    model = pin.buildReducedModel(full, off, q_ref) if off else full
    return model, model.getFrameId(entry.tip)


def _configuration(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Our joint angles as Pinocchio's configuration (a continuous joint is cos, sin)."""
    out = []
    for jid in range(1, model.njoints):
        angle = q[jid - 1]
        out += [math.cos(angle), math.sin(angle)] if model.joints[jid].nq == 2 else [angle]
    return np.array(out)


def _states(robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.q_min, -np.pi)
    hi = np.minimum(robot.q_max, np.pi)
    k = robot.n_joints
    return rng.uniform(lo, hi, (n, k)), rng.normal(size=(n, k)), rng.normal(size=(n, k))


def _close(ours: np.ndarray, theirs: np.ndarray) -> bool:
    return bool(np.linalg.norm(ours - theirs) <= 1e-9 * max(np.linalg.norm(theirs), 1e-12))


@pytest.mark.parametrize("name", URDF_ARMS)
def test_the_arm_agrees_with_pinocchio_on_the_same_file(name: str) -> None:
    robot = registry.arm(name)
    model, tool = _pinocchio(name)
    assert model.nv == robot.n_joints
    assert [model.names[j] for j in range(1, model.njoints)] == [j.name for j in robot.joints]
    data = model.createData()
    kin, rnea = kinematics_function(robot), dynamics_function(robot)
    qs, qds, qdds = _states(robot, 25, seed=5)
    for q, qd, qdd in zip(qs, qds, qdds, strict=True):
        rot, pos, jac = (np.array(v) for v in kin(q))
        qp = _configuration(model, q)
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        for i in range(1, robot.n_joints + 1):
            assert _close(pos[:, i], data.oMi[i].translation), (name, i)
            assert _close(rot[:, 3 * i : 3 * i + 3], data.oMi[i].rotation), (name, i)
        assert _close(pos[:, -1], data.oMf[tool].translation), name
        assert _close(rot[:, -3:], data.oMf[tool].rotation), name
        theirs = pin.computeFrameJacobian(model, data, qp, tool, pin.LOCAL_WORLD_ALIGNED)
        for k in range(robot.n_joints):
            assert _close(jac[:, k], theirs[:, k]), (name, k)
        torque = np.array(rnea(q, qd, qdd)).ravel()
        assert _close(torque, pin.rnea(model, data, qp, qd, qdd)), name


def test_a_continuous_joint_has_no_position_limit() -> None:
    kinova = registry.arm("kinova")
    free = [j.name for j in kinova.joints if math.isinf(j.q_min) and math.isinf(j.q_max)]
    assert free  # the Jaco's continuous joints
    assert all(j.q_min < j.q_max for j in kinova.joints)


def test_an_unknown_arm_lists_the_registered_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown arm 'ur6'.*xarm7"):
        registry.arm("ur6")


def test_bench_arm_check_passes_a_good_arm_and_fails_a_disagreement(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark.cli import main

    path = str(example_robot_data_file("robots/xarm_description/urdf/xarm7.urdf"))
    assert main(["arm", "check", path, "--tip", "link_eef", "--states", "10"]) == 0
    out = capsys.readouterr().out
    assert out.rstrip().endswith("passed") and "RNEA torques" in out
    assert re.search(r"link4 +0  mesh +\d+ +[\d.]+ +[\d.]+", out)
    assert (
        main(["arm", "check", path, "--tip", "link_eef", "--base", "link_base", "--states", "5"])
        == 0
    )
    capsys.readouterr()
    monkeypatch.setattr("problems.robot.check.TOLERANCE", 0.0)  # no arm agrees to the last bit
    assert main(["arm", "check", path, "--tip", "link_eef", "--states", "3"]) == 1
    assert "FAILED: the model disagrees with Pinocchio" in capsys.readouterr().out


def test_bench_arm_check_names_what_it_cannot_represent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmark.cli import main

    urdf = tmp_path / "slider.urdf"
    urdf.write_text(
        '<robot name="s"><link name="base"/><link name="l1"/>'
        '<joint name="slide" type="prismatic"><parent link="base"/><child link="l1"/>'
        '<axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    assert main(["arm", "check", str(urdf), "--tip", "l1"]) == 2
    assert "joint 'slide' on the chain 'base' -> 'l1' is prismatic" in capsys.readouterr().err
    assert main(["arm", "check", str(tmp_path / "none.urdf"), "--tip", "l1"]) == 2


def test_bench_arm_list_shows_every_arm(capsys: pytest.CaptureFixture[str]) -> None:
    from benchmark.cli import main

    assert main(["arm", "list"]) == 0
    out = capsys.readouterr().out
    for name in registry.names():
        assert re.search(rf"^{name} +\d joints, +\d+ capsules", out, re.M), name
    assert "xarm7.urdf sha256:" in out


def _straight_task(name: str, q_deg: tuple[float, ...], k_null: float):
    """A short tool motion from the arm's pose at ``q_deg``, with the given null-space gain."""
    import casadi as ca

    from problems.planning.problem import TrajectoryProblem
    from problems.planning.settings import PlanningSettings, Sphere
    from problems.robot.kinematics import kinematics_function, matrix_to_rpy

    robot = registry.arm(name)
    rot, pos, _ = kinematics_function(robot)(np.deg2rad(q_deg))
    p = np.array(pos)[:, -1]
    rpy = tuple(np.rad2deg(np.array(matrix_to_rpy(ca.DM(np.array(rot)[:, -3:]))).ravel()))
    settings = PlanningSettings(
        n_steps=200, t_final=1.5, kp=80.0, k_null=k_null, joint_limits_deg=None,
        obstacles=(Sphere((p[0] + 0.1, p[1] + 0.15, p[2] + 0.02), 0.05),),
        start_position=tuple(p), start_rpy_deg=rpy, goal_position=(p[0], p[1] + 0.3, p[2] - 0.1),
        goal_rpy_deg=rpy, q_init_deg=q_deg, period_bounds=(37.5, 375.0),
    )  # fmt: skip
    return TrajectoryProblem(robot, settings, name=f"{name}-task", backend="vm")


@pytest.mark.parametrize(
    ("name", "q_deg", "redundant"),
    [("ur5_robot", (0, -90, 90, -90, -90, 0), False), ("xarm7", (0, -30, 0, 60, 0, 90, 0), True)],
)
def test_a_six_joint_arm_runs_the_same_formulation_without_a_null_space(
    name: str, q_deg: tuple[float, ...], redundant: bool
) -> None:
    """With 6 joints the task Jacobian is square, so the joint-limit term only acts through the
    damping (near singularities): it moves the joints by a ten-millionth of the motion."""
    sims = []
    for k_null in (-2.7, 0.0):
        problem = _straight_task(name, q_deg, k_null)
        sims.append(problem.simulate(np.random.default_rng(1).uniform(problem.xl, problem.xu)))
    assert np.isfinite(sims[0].F).all() and np.isfinite(sims[0].q).all()
    moved = np.abs(sims[0].q - sims[0].q[0]).max()
    shift = np.abs(sims[0].q - sims[1].q).max()
    assert moved > 0.1
    assert (shift > 1e-2 * moved) if redundant else (shift < 1e-5 * moved)
