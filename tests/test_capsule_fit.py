"""Capsules fitted to collision meshes (problems.robot.capsule_fit): conservative on every mesh
of the arms example-robot-data ships, exact on shapes whose enclosing capsule is known, and
joined to the arm's identity."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from problems.robot import capsule_fit
from problems.robot.urdf import URDFError, load_urdf, load_urdf_with_fits, mesh_path

erd = pytest.importorskip("problems.robot.arms")


def _arm_files() -> list[Path]:
    """Every URDF of example-robot-data with 6 or 7 revolute joints and a collision mesh."""
    root = erd.example_robot_data_file("xarm_description/urdf/xarm7.urdf").parents[2]
    found = []
    for path in sorted(root.rglob("*.urdf")):
        text = path.read_text(errors="replace")
        joints = len(re.findall(r'type="(?:revolute|continuous)"', text))
        if 6 <= joints <= 7 and re.search(r"<collision>.*?<mesh", text, re.S):
            found.append(path)
    return found


def _inside(fit: capsule_fit.Fit, points: np.ndarray) -> np.ndarray:
    """How far (m) each point lies inside the union of the fit's capsules (> 0: inside)."""
    return np.max([c.radius - c.distance(points) for c in fit.capsules], axis=0)


def test_every_collision_mesh_of_the_shipped_arms_lies_inside_its_capsules(tmp_path: Path) -> None:
    files = _arm_files()
    assert len(files) >= 10  # xarm7, kinova, the URs, the SO arms, TALOS' arm, z1, ...
    checked = 0
    for urdf in files:
        for uri, scale in re.findall(
            r'<collision>.*?<mesh filename="([^"]+)"(?: scale="([^"]+)")?', urdf.read_text(), re.S
        ):
            path = mesh_path(uri, urdf, (), "link", 0)
            factors = tuple(float(v) for v in scale.split()) if scale else (1.0, 1.0, 1.0)
            fit, _ = capsule_fit.fit_file(path, factors, cache_dir=tmp_path)
            mesh = capsule_fit.load_mesh(path, factors)
            assert _inside(fit, np.asarray(mesh.vertices)).min() >= 0.5 * capsule_fit.SLACK, uri
            # and so does every point of the surface, not only the vertices
            surface, _ = trimesh.sample.sample_surface(mesh, 500, seed=0)
            assert _inside(fit, surface).min() >= 0, f"{uri}: its surface sticks out"
            assert 1 <= len(fit.capsules) <= capsule_fit.MAX_PIECES
            assert fit.ratio >= 1 and fit.margin >= 0
            checked += 1
    assert checked >= 50


def test_a_capsule_is_covered_by_itself_and_a_box_by_a_measured_ratio() -> None:
    mesh = trimesh.creation.capsule(height=0.4, radius=0.05, count=[32, 32])
    fit = capsule_fit.fit_mesh(mesh)
    (cap,) = fit.capsules
    assert cap.radius == pytest.approx(0.05, abs=1e-5)
    assert np.linalg.norm(np.subtract(cap.b, cap.a)) == pytest.approx(0.4, abs=1e-4)
    assert fit.ratio == pytest.approx(1.0, abs=0.01) and fit.margin < 1e-3
    box = capsule_fit.fit_mesh(trimesh.creation.box(extents=(0.3, 0.1, 0.1)))
    assert (
        _inside(box, np.asarray(trimesh.creation.box(extents=(0.3, 0.1, 0.1)).vertices)).min() >= 0
    )
    assert 1 < box.ratio <= capsule_fit.MAX_RATIO or len(box.capsules) == capsule_fit.MAX_PIECES
    ball = capsule_fit.fit_mesh(trimesh.creation.icosphere(subdivisions=3, radius=0.2))
    assert len(ball.capsules) == 1 and ball.capsules[0].radius == pytest.approx(0.2, abs=1e-4)


def test_the_enclosing_circle_is_the_smallest() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        pts = rng.normal(size=(int(rng.integers(3, 60)), 2))
        centre, r = capsule_fit.enclosing_circle(pts)
        assert np.linalg.norm(pts - centre, axis=1).max() <= r * (1 + 1e-9)
        # no circle centred nearby is smaller: the radius needed grows in every direction
        for step in np.eye(2) * 1e-4:
            for moved in (centre + step, centre - step):
                assert np.linalg.norm(pts - moved, axis=1).max() >= r - 1e-12


def test_an_arm_with_meshes_loads_with_fitted_capsules_and_their_hashes_in_its_identity() -> None:
    path = erd.example_robot_data_file("xarm_description/urdf/xarm7.urdf")
    with pytest.raises(URDFError, match=r"link 'link_base': collision element 0 is a mesh"):
        load_urdf(path, "link7", collision="primitives")
    robot, fits = load_urdf_with_fits(path, "link7")  # auto: the file has meshes only
    assert robot.n_joints == 7 and len(robot.capsules) == sum(len(f.fit.capsules) for f in fits)
    assert {f.link for f in fits} == {f"link{i}" for i in range(1, 8)} | {"link_base"}
    assert all(len(f.sha256) == 64 for f in fits)
    assert f" fit v{capsule_fit.FIT_VERSION} ratio 2 pieces 4 elements sha256:" in robot.source
    tighter = load_urdf(path, "link7", fit_pieces=6)
    assert tighter.source != robot.source and len(tighter.capsules) > len(robot.capsules)
    with pytest.raises(URDFError, match="collision='sketch'; use one of auto, primitives, fit"):
        load_urdf(path, "link7", collision="sketch")


def test_a_primitive_arm_keeps_its_capsules_and_its_identity() -> None:
    panda = erd.panda_arm()
    assert " fit " not in panda.source and len(panda.capsules) == 13


def test_a_mesh_that_cannot_be_found_names_the_link_and_the_fix(tmp_path: Path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="a"><link name="base"/><link name="l1"><collision><geometry>'
        '<mesh filename="package://nowhere/m.stl"/></geometry></collision></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    with pytest.raises(
        URDFError,
        match=r"link 'l1': collision element 0: mesh 'package://nowhere/m.stl' is not under",
    ):
        load_urdf(urdf, "l1", collision="fit")
