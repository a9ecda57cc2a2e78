"""Figures a reader can trust: true-scale arm, nodes where the collision model puts them, front
ranges robust to outliers, per-joint limits, one rollout per solution, cropped PNG and PDF."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any
from unittest import mock

import casadi as ca
import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure

from benchmark.figures import objectives, output
from benchmark.figures import robot as robot_figures
from problems.planning.problem import TrajectoryProblem
from problems.planning.settings import PlanningSettings
from problems.robot.arms import paper_arm
from problems.robot.kinematics import (
    chain_frames,
    kinematics_function,
    local_rotations,
    node_positions,
)
from problems.robot.model import RobotModel
from problems.robot.trig import sincos_for

#: a short grid keeps the VM rollouts fast; the figures do not depend on N
SETTINGS = PlanningSettings(n_steps=40)


def _problem(robot: RobotModel, settings: PlanningSettings = SETTINGS) -> TrajectoryProblem:
    return TrajectoryProblem(robot, settings, backend="vm")


def _middle(problem: TrajectoryProblem) -> np.ndarray:
    return np.asarray((problem.xl + problem.xu) / 2, dtype=float)


@pytest.fixture(scope="module")
def paper() -> TrajectoryProblem:
    return _problem(paper_arm())


@pytest.fixture(scope="module")
def offset_robot() -> RobotModel:
    """The paper arm with its elbow node moved off the frame-4 origin, in frame 4's axes."""
    arm = paper_arm()
    nodes = tuple(
        replace(nd, offset=(0.25, -0.15, 0.1)) if nd.name == "E" else nd for nd in arm.nodes
    )
    return replace(arm, nodes=nodes)


# --- 1. the arm at true scale -------------------------------------------------------------------
def test_arm_figure_has_the_same_metres_per_unit_on_every_axis(paper: TrajectoryProblem) -> None:
    fig = robot_figures.arm_figure(paper, _middle(paper), "t")
    ax: Any = fig.axes[0]  # an Axes3D
    spans = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
    box = np.asarray(ax.get_box_aspect(), dtype=float)
    np.testing.assert_allclose(spans / spans[0], box / box[0], rtol=1e-12)
    # the limits hold everything drawn: every snapshot's links and the whole obstacle
    lo, hi = np.array([ax.get_xlim(), ax.get_ylim(), ax.get_zlim()]).T
    for line in ax.lines:
        pts = np.asarray(line.get_data_3d(), dtype=float).T
        assert (pts >= lo).all() and (pts <= hi).all()
    for obs in paper.settings.obstacles:
        assert (np.asarray(obs.center) - obs.radius >= lo).all()
        assert (np.asarray(obs.center) + obs.radius <= hi).all()
    # one tick spacing on all three axes
    steps = {float(np.diff(a.get_major_locator()())[0]) for a in (ax.xaxis, ax.yaxis, ax.zaxis)}
    assert len(steps) == 1


# --- 2. collision nodes where the kinematics put them ---------------------------------------------
def test_drawn_nodes_are_the_nodes_the_clearance_uses(offset_robot: RobotModel) -> None:
    problem = _problem(offset_robot)
    sim = problem.simulate(_middle(problem))
    drawn = robot_figures.arm_node_positions(problem, sim.q)
    assert drawn["E"].shape == (len(sim.t), 3)

    # the rollout's own construction (point.ik_point), evaluated here on its own
    q = ca.SX.sym("q", offset_robot.n_joints)
    cos_q, sin_q = sincos_for(problem.settings.numerics)(q)
    frames = chain_frames(offset_robot, local_rotations(offset_robot, cos_q, sin_q))
    nodes = node_positions(offset_robot, frames)
    rollout_nodes = ca.Function("nodes", [q], [nodes["E"]])
    for n in (0, len(sim.t) // 2, len(sim.t) - 1):
        np.testing.assert_array_equal(drawn["E"][n], np.array(rollout_nodes(sim.q[n])).ravel())

    # and end to end: the clearances computed from the drawn nodes are the rollout's
    obs = problem.settings.obstacles[0]
    z = np.asarray(obs.center)
    for c, cap in enumerate(offset_robot.capsules):
        a, b = drawn[cap.start], drawn[cap.end]
        ab = b - a
        lam = np.clip(np.einsum("ij,ij->i", z - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        d = np.linalg.norm(z - a - lam[:, None] * ab, axis=1) - cap.radius - obs.radius
        for sph in (s for s in offset_robot.spheres if s.link == cap.name):
            d = np.minimum(d, np.linalg.norm(z - drawn[sph.node], axis=1) - sph.radius - obs.radius)
        np.testing.assert_allclose(d, sim.link_clearance[:, c], rtol=0, atol=1e-12)

    # the old drawing (frame origin + unrotated offset) is somewhere else
    kin = kinematics_function(offset_robot)
    elbow = offset_robot.node("E")
    for n in (0, len(sim.t) - 1):
        naive = np.array(kin(sim.q[n])[1])[:, elbow.frame] + np.asarray(elbow.offset)
        assert np.linalg.norm(naive - drawn["E"][n]) > 0.05


def test_arm_figure_draws_the_links_between_those_nodes(offset_robot: RobotModel) -> None:
    problem = _problem(offset_robot)
    x = _middle(problem)
    snapshots = 4
    fig = robot_figures.arm_figure(problem, x, "t", snapshots=snapshots)
    sim = problem.simulate(x)
    idx = np.linspace(0, len(sim.t) - 1, snapshots).astype(int)
    nodes = robot_figures.arm_node_positions(problem, sim.q[idx])
    lines: Any = fig.axes[0].lines  # Line3D
    caps = offset_robot.capsules
    for k in range(snapshots):
        for c, cap in enumerate(caps):
            ends = np.asarray(lines[k * len(caps) + c].get_data_3d(), dtype=float).T
            np.testing.assert_array_equal(ends, np.vstack([nodes[cap.start][k], nodes[cap.end][k]]))


def test_node_positions_of_a_bare_robot_and_a_bad_shape(paper: TrajectoryProblem) -> None:
    q = np.full(7, 0.3)
    from_robot = robot_figures.arm_node_positions(paper.robot, q)
    from_problem = robot_figures.arm_node_positions(paper, q)
    assert set(from_robot) == {nd.name for nd in paper.robot.nodes}
    for name, p in from_problem.items():
        assert p.shape == (3,)
        np.testing.assert_allclose(from_robot[name], p, rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match=r"q has shape \(6,\); expected \(7,\)"):
        robot_figures.arm_node_positions(paper, np.zeros(6))


# --- 3. front ranges -------------------------------------------------------------------------------
def _texts(fig: Figure) -> str:
    return " | ".join(t.get_text() for ax in fig.axes for t in ax.texts)


def test_one_extreme_point_does_not_set_the_front_axes() -> None:
    rng = np.random.default_rng(1)
    good = rng.random((40, 3))
    outlier = np.array([[0.5, 0.5, 1000.0]])
    labels = ["f1: a (m)", "f2: b (s)", "f3: c (J)"]
    fig = objectives.fronts_figure(
        {"a": [good], "b": [np.vstack([rng.random((5, 3)), outlier])]}, labels
    )
    ax3: Any = fig.axes[0]  # an Axes3D
    ax12, ax13, ax23 = fig.axes[1:]
    for ax in (ax13, ax23):
        top = ax.get_ylim()[1]
        assert 1.0 < top < 1.5  # the data's [0, 1], not 1000
        assert "1 point beyond the range" in " ".join(t.get_text() for t in ax.texts)
        assert "f3 up to 1000" in " ".join(t.get_text() for t in ax.texts)
    assert ax3.get_zlim()[1] < 1.5 and "1 point beyond" in " ".join(t.get_text() for t in ax3.texts)
    assert not ax12.texts  # f1-f2 holds every point
    # the outlier is drawn as a cross in the blank band at the top border of f3
    lo, hi = ax13.get_ylim()
    crosses = [np.asarray(c.get_offsets()) for c in ax13.collections]
    crosses = [c for c in crosses if len(c) == 1]
    assert any(hi > y > 1.0 for _, y in np.concatenate(crosses))
    assert lo <= good[:, 2].min()


def test_a_front_without_outliers_is_shown_whole() -> None:
    f = np.column_stack([np.linspace(0, 1, 30), 1 - np.sqrt(np.linspace(0, 1, 30))])
    f = np.vstack([f, [[0.05, 1.6]]])  # a lone end, but within one core width (0.88) of P95
    fig = objectives.fronts_figure({"a": [f]}, ["f1", "f2"])
    (ax,) = fig.axes
    assert ax.get_xlim()[0] < 0 < 1 < ax.get_xlim()[1]
    assert ax.get_ylim()[0] < 0 and ax.get_ylim()[1] > 1.6
    assert "beyond" not in _texts(fig)
    window = objectives.front_range(f)
    np.testing.assert_allclose(window.data, [[0.0, 1.0], [0.0, 1.6]])


def test_front_range_of_a_constant_objective_is_visible() -> None:
    window = objectives.front_range(np.array([[2.0, 5.0], [2.0, 6.0]]))
    assert window.axis[0, 0] < 2.0 < window.axis[0, 1]


# --- 4. joint limits per joint ---------------------------------------------------------------------
def _limit_lines(fig: Figure) -> list[tuple[float, str]]:
    ax = fig.axes[0]
    out = []
    for line in ax.lines:
        y = np.asarray(line.get_ydata(), dtype=float)
        if line.get_linestyle() == ":" and len(y) == 2 and y[0] == y[1]:
            out.append((float(y[0]), str(line.get_color())))
    return out


def test_each_joint_has_its_limits_in_its_colour_when_they_differ() -> None:
    lo = -np.deg2rad(np.arange(80.0, 115.0, 5.0))
    hi = np.deg2rad(np.arange(95.0, 130.0, 5.0))
    robot = paper_arm().with_limits(lo, hi)
    problem = _problem(robot, replace(SETTINGS, joint_limits_deg=None))
    fig = robot_figures.trajectory_figure(problem, _middle(problem), "t")
    colours = [str(line.get_color()) for line in fig.axes[0].lines[:7]]
    got = sorted(_limit_lines(fig))
    want = sorted(
        [(float(np.rad2deg(v)), c) for v, c in zip(lo, colours, strict=True)]
        + [(float(np.rad2deg(v)), c) for v, c in zip(hi, colours, strict=True)]
    )
    assert got == want


def test_equal_limits_are_one_pair_of_lines(paper: TrajectoryProblem) -> None:
    fig = robot_figures.trajectory_figure(paper, _middle(paper), "t")
    assert sorted(v for v, _ in _limit_lines(fig)) == pytest.approx([-100.0, 100.0])
    assert {c for _, c in _limit_lines(fig)} == {"k"}


# --- 5. one rollout per solution -------------------------------------------------------------------
def test_the_two_figures_of_a_solution_share_one_rollout(
    offset_robot: RobotModel, monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = _problem(offset_robot)
    calls = []
    real = problem.simulate

    def counted(x: np.ndarray) -> Any:
        calls.append(1)
        return real(x)

    monkeypatch.setattr(problem, "simulate", counted)
    x = _middle(problem)
    robot_figures.trajectory_figure(problem, x, "t")
    robot_figures.arm_figure(problem, x, "t")
    assert len(calls) == 1
    sim = robot_figures.simulation(problem, x)
    assert len(calls) == 1
    robot_figures.trajectory_figure(problem, x, sim=sim)  # a given rollout is used as it is
    assert len(calls) == 1
    with pytest.raises(ValueError, match="sim is the rollout of x="):
        robot_figures.arm_figure(problem, x + 1.0, sim=sim)


def test_a_problem_that_is_not_a_trajectory_problem_is_refused() -> None:
    with pytest.raises(ValueError, match="not a trajectory problem"):
        robot_figures.trajectory_figure("zdt1", np.zeros(12))  # type: ignore[arg-type]


# --- saving ----------------------------------------------------------------------------------------
def _line_figure(off_canvas: bool) -> Figure:
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("x (m)")
    fig.subplots_adjust(bottom=0.15)  # the label ends 0.02 in above the bottom edge
    if off_canvas:
        fig.text(0.5, -0.15, "a note below the canvas")
    return fig


@pytest.mark.parametrize("case", ["trajectory", "border off canvas", "drawing off canvas"])
def test_saved_png_is_matplotlibs_tight_crop(
    tmp_path: Path, paper: TrajectoryProblem, case: str
) -> None:
    if case == "trajectory":
        fig = robot_figures.trajectory_figure(paper, _middle(paper), "t")
    else:
        fig = _line_figure(off_canvas=case == "drawing off canvas")
    with mock.patch.object(output, "_crop", wraps=output._crop) as crop:
        png, pdf = output.save_figure(fig, tmp_path, "fig")
    assert crop.called == (case != "drawing off canvas")  # else a second pass enlarges it
    assert pdf.read_bytes().startswith(b"%PDF") and pdf.stat().st_size > 1000
    ours = matplotlib.image.imread(png)
    fig.savefig(tmp_path / "ref.png", dpi=output.PNG_DPI, bbox_inches="tight")
    ref = matplotlib.image.imread(tmp_path / "ref.png")
    assert abs(ours.shape[0] - ref.shape[0]) <= 1 and abs(ours.shape[1] - ref.shape[1]) <= 1
    h, w = min(ours.shape[0], ref.shape[0]), min(ours.shape[1], ref.shape[1])
    assert np.abs(ours[:h, :w, :3] - ref[:h, :w, :3]).mean() < 0.02
    assert fig.dpi == Figure().dpi  # the figure is left as it was
    assert not list(tmp_path.glob(".*tmp*"))
