"""Arms from URDF: the Panda read by our loader against Pinocchio's own URDF parser.

The oracle is built by Pinocchio from the same file (fingers locked with its reduced model),
so a wrong placement, a wrongly lumped body or a misplaced capsule shows as a disagreement.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from problems.robot import URDFError, load_urdf, panda_arm
from problems.robot.arms import PANDA_TIP, PANDA_URDF, example_robot_data_file
from problems.robot.dynamics import dynamics_function
from problems.robot.kinematics import kinematics_function
from tests.test_robot import random_states

FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def panda_file() -> str:
    return str(example_robot_data_file(PANDA_URDF))


def pinocchio_panda(finger: float = 0.0) -> tuple[pin.Model, pin.GeometryModel]:
    """Pinocchio's model of the URDF with both fingers locked at ``finger`` (m)."""
    full = pin.buildModelFromUrdf(panda_file())
    geom = pin.buildGeomFromUrdf(full, panda_file(), pin.GeometryType.COLLISION)
    q_ref = pin.neutral(full)
    ids = [full.getJointId(name) for name in FINGERS]
    for jid in ids:
        q_ref[full.joints[jid].idx_q] = finger
    model, geom = pin.buildReducedModel(full, geom, ids, q_ref)
    return model, geom


def vector_close(ours: np.ndarray, theirs: np.ndarray, rtol: float = 1e-9) -> bool:
    """‖ours − theirs‖ ≤ rtol·‖theirs‖ (the issue's tolerance, relative to the vector's norm)."""
    return bool(np.linalg.norm(ours - theirs) <= rtol * np.linalg.norm(theirs))


def test_panda_chain_limits_and_geometry_counts() -> None:
    robot = panda_arm()
    assert robot.n_joints == 7
    assert [j.name for j in robot.joints] == [f"panda_joint{i}" for i in range(1, 8)]
    # asymmetric limits straight from the file (joint 4 is never straight, joint 6 mostly > 0)
    assert robot.joints[3].q_min == pytest.approx(-3.0718)
    assert robot.joints[3].q_max == pytest.approx(-0.0698)
    assert robot.joints[5].q_max == pytest.approx(3.7525)
    np.testing.assert_array_equal(robot.velocity_max, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_array_equal(robot.effort_max, [87.0] * 4 + [12.0] * 3)
    assert robot.has_actuator_limits
    assert len(robot.capsules) == 13
    # the hand and both fingers are lumped into link 7's frame
    assert {
        robot.node(c.start).frame for c in robot.capsules if "hand" in c.name or "finger" in c.name
    } == {7}


def test_frames_and_jacobian_match_pinocchio_urdf() -> None:
    robot = panda_arm()
    model, _ = pinocchio_panda()
    data = model.createData()
    tcp = model.getFrameId(PANDA_TIP)
    kin = kinematics_function(robot)
    qs, _, _ = random_states(robot, 120, seed=3)
    for q in qs:
        rot, pos, jac = (np.array(v) for v in kin(q))
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        for i in range(1, robot.n_joints + 1):
            assert vector_close(pos[:, i], data.oMi[i].translation)
            for k in range(3):
                assert vector_close(rot[:, 3 * i + k], data.oMi[i].rotation[:, k])
        assert vector_close(pos[:, -1], data.oMf[tcp].translation)
        for k in range(3):
            assert vector_close(rot[:, -3 + k], data.oMf[tcp].rotation[:, k])
        pin_jac = pin.computeFrameJacobian(model, data, q, tcp, pin.LOCAL_WORLD_ALIGNED)
        for k in range(robot.n_joints):
            assert vector_close(jac[:, k], pin_jac[:, k])


def test_rnea_matches_pinocchio_urdf() -> None:
    robot = panda_arm()
    model, _ = pinocchio_panda()
    data = model.createData()
    rnea = dynamics_function(robot)
    qs, qds, qdds = random_states(robot, 120, seed=4)
    static = []
    for q, qd, qdd in zip(qs, qds, qdds, strict=True):
        ours = np.array(rnea(q, qd, qdd)).ravel()
        assert vector_close(ours, pin.rnea(model, data, q, qd, qdd)), q
        static.append(np.array(rnea(q, np.zeros(7), np.zeros(7))).ravel())
    # guards the oracle: gravity loads the shoulder by tens of N·m in some poses
    assert np.abs(np.array(static)[:, 1]).max() > 20.0


@pytest.mark.parametrize("finger", [0.0, 0.04])
def test_capsules_sit_on_pinocchios_collision_cylinders(finger: float) -> None:
    """Every capsule's segment is the axis of one of Pinocchio's collision cylinders on the same
    joint, with its radius; opened fingers (the mimic joint following) move both finger capsules."""
    robot = (
        panda_arm()
        if finger == 0.0
        else load_urdf(panda_file(), PANDA_TIP, locked={"panda_finger_joint1": finger})
    )
    _, geom = pinocchio_panda(finger)
    cylinders = [o for o in geom.geometryObjects if type(o.geometry).__name__ == "Cylinder"]
    assert len(cylinders) == len(robot.capsules) == 13
    unmatched = list(cylinders)
    for cap in robot.capsules:
        a, b = (np.asarray(robot.node(n).offset) for n in (cap.start, cap.end))
        frame = robot.node(cap.start).frame
        match = [
            o
            for o in unmatched
            if o.parentJoint == frame
            and np.linalg.norm(o.placement.translation - (a + b) / 2) < 1e-4
            and o.geometry.radius == cap.radius
        ]
        assert len(match) == 1, cap
        cyl = match[0]
        unmatched.remove(cyl)
        axis = cyl.placement.rotation[:, 2]
        assert abs(abs(axis @ (b - a)) - np.linalg.norm(b - a)) < 1e-4
        assert abs(2 * cyl.geometry.halfLength - np.linalg.norm(b - a)) < 2e-4
    left = np.asarray(robot.node("panda_leftfinger/a").offset)
    right = np.asarray(robot.node("panda_rightfinger/a").offset)
    # the fingers' screw mounts are 15 mm either side of the hand's centre plane, plus the opening
    assert np.linalg.norm((left - right)[:2]) == pytest.approx(2 * (0.015 + finger), abs=1e-12)


# --- synthetic descriptions: what the loader accepts and refuses -------------------------------
def _urdf(tmp_path: Path, collisions: str, extra: str = "") -> Path:
    text = f"""\
    <?xml version="1.0"?>
    <robot name="toy">
      <link name="base"/>
      <link name="arm">
        <inertial><origin xyz="0.1 0 0"/><mass value="2.0"/>
          <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
        {collisions}
      </link>
      <link name="tip"><inertial><origin xyz="0 0 0.05"/><mass value="1.0"/>
          <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
      </link>
      <joint name="j1" type="revolute">
        <parent link="base"/><child link="arm"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="2" effort="10" velocity="1.5"/>
      </joint>
      <joint name="fix" type="fixed">
        <parent link="arm"/><child link="tip"/><origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/>
      </joint>
      {extra}
    </robot>
    """
    path = tmp_path / "toy.urdf"
    path.write_text(textwrap.dedent(text))
    return path


def _sphere(xyz: str, r: float) -> str:
    return (
        f'<collision><origin xyz="{xyz}"/><geometry><sphere radius="{r}"/></geometry></collision>'
    )


def test_lone_sphere_is_a_zero_length_capsule_and_fixed_links_are_lumped(tmp_path: Path) -> None:
    robot = load_urdf(_urdf(tmp_path, _sphere("0.2 0 0", 0.05)), "tip")
    (cap,) = robot.capsules
    assert cap.start == cap.end and cap.radius == 0.05
    assert robot.node(cap.start).offset == (0.2, 0.0, 0.0)
    body = robot.bodies[0]
    assert body.mass == 3.0
    np.testing.assert_allclose(body.com, [(2 * 0.1 + 1 * 0.35) / 3, 0, 0], atol=1e-15)
    # parallel axis: Izz = 0.03 + 0.001 + 2·d1² + 1·d2², d the COMs' distances to the common one
    d1, d2 = 0.1 - body.com[0], 0.35 - body.com[0]
    assert body.inertia[2][2] == pytest.approx(0.03 + 0.001 + 2 * d1**2 + d2**2, rel=1e-12)
    assert robot.tool.translation == pytest.approx((0.3, 0.0, 0.0))
    assert (robot.joints[0].velocity_max, robot.joints[0].effort_max) == (1.5, 10.0)


def test_cylinder_with_end_spheres_is_a_capsule_within_tolerance(tmp_path: Path) -> None:
    cyl = '<collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.04" length="0.2"/></geometry></collision>'
    shifted = _sphere("0 0 0.00005", 0.04) + _sphere("0 0 0.2", 0.04)
    robot = load_urdf(_urdf(tmp_path, cyl + shifted), "tip")
    (cap,) = robot.capsules
    ends = sorted(robot.node(n).offset[2] for n in (cap.start, cap.end))
    assert ends == pytest.approx([0.00005, 0.2], abs=1e-15)  # the sphere centres, not the caps
    with pytest.raises(URDFError, match=r"no sphere of its radius .* tolerance 1e-05"):
        load_urdf(_urdf(tmp_path, cyl + shifted), "tip", capsule_tolerance=1e-5)


@pytest.mark.parametrize(
    ("geometry", "message"),
    [
        ('<mesh filename="arm.stl"/>', "is a mesh"),
        ('<box size="0.1 0.1 0.1"/>', "is a box"),
        ('<cylinder radius="0.04" length="0.2"/>', "a bare cylinder is not a capsule"),
    ],
)
def test_unsupported_collision_geometry_is_refused(
    tmp_path: Path, geometry: str, message: str
) -> None:
    path = _urdf(tmp_path, f"<collision><geometry>{geometry}</geometry></collision>")
    with pytest.raises(URDFError, match=message):
        load_urdf(path, "tip", collision="primitives")


@pytest.mark.parametrize(
    ("geometry", "half_extents"),
    [
        ('<box size="0.1 0.2 0.3"/>', (0.05, 0.1, 0.15)),
        ('<cylinder radius="0.04" length="0.2"/>', (0.04, 0.04, 0.1)),
    ],
)
def test_a_box_or_a_bare_cylinder_is_covered_by_fitted_capsules(
    tmp_path: Path, geometry: str, half_extents: tuple[float, float, float]
) -> None:
    path = _urdf(tmp_path, f"<collision><geometry>{geometry}</geometry></collision>")
    robot = load_urdf(
        path, "tip", collision="fit"
    )  # auto would too: not every element is a primitive
    assert robot.capsules and " fit v" in robot.source
    # the shape's outermost points, in the link's frame (the element has no origin), are inside
    if "box" in geometry:  # its corners
        corners = np.array(np.meshgrid(*[(-h, h) for h in half_extents])).reshape(3, -1).T
    else:  # the rims of its two end faces
        phi = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        r, h = half_extents[0], half_extents[2]
        corners = np.vstack(
            [np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full(24, z)]) for z in (-h, h)]
        )
    nodes = {n.name: np.asarray(n.offset) for n in robot.nodes}
    for corner in corners:
        gaps = []
        for cap in robot.capsules:
            a, b = nodes[cap.start], nodes[cap.end]
            t = np.clip((corner - a) @ (b - a) / max((b - a) @ (b - a), 1e-300), 0, 1)
            gaps.append(np.linalg.norm(corner - (a + t * (b - a))) - cap.radius)
        assert min(gaps) <= 0


def test_bad_chain_requests_are_refused_with_the_valid_choices(tmp_path: Path) -> None:
    path = _urdf(tmp_path, _sphere("0 0 0", 0.05))
    with pytest.raises(URDFError, match="tip_link='hand' is not a link; links: arm, base, tip"):
        load_urdf(path, "hand")
    with pytest.raises(URDFError, match="no movable joint named 'nope'"):
        load_urdf(path, "tip", locked={"nope": 0.0})
    with pytest.raises(URDFError, match="does not exist"):
        load_urdf(tmp_path / "missing.urdf", "tip")
    prismatic = _urdf(
        tmp_path,
        _sphere("0 0 0", 0.05),
        '<link name="slide"/><joint name="p" type="prismatic"><parent link="tip"/>'
        '<child link="slide"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" '
        'velocity="1"/></joint>',
    )
    with pytest.raises(URDFError, match=r"joint 'p' on the chain .* is prismatic"):
        load_urdf(prismatic, "slide")
    # off the chain the same joint is locked (at 0, within its limits) and the model loads
    assert load_urdf(prismatic, "tip").n_joints == 1


def test_the_robots_identity_follows_its_file(tmp_path: Path) -> None:
    """A changed URDF must not pass for the same problem: its hash is in the run key."""
    path = _urdf(tmp_path, _sphere("0.2 0 0", 0.05))
    first = load_urdf(path, "tip").source
    assert first.startswith("toy.urdf sha256:") and first == load_urdf(path, "tip").source
    path.write_text(path.read_text().replace('radius="0.05"', 'radius="0.06"'))
    assert load_urdf(path, "tip").source != first
