"""The Panda problems: registry facts, the speed and torque constraints, simulate vs evaluate,
the missing-data message, and the NumPy baseline on the same arm."""

from __future__ import annotations

import importlib.metadata
from dataclasses import replace

import numpy as np
import pytest

import problems
from problems.planning.problem import TrajectoryProblem
from problems.robot import arms
from problems.scenes import PANDA_SETTINGS, PANDA_T_FINAL
from tests.numpy_rollout import numpy_rollout
from tests.test_collision import brute_force_clearance

N_STEPS = 120


def random_x(problem: TrajectoryProblem, n: int, seed: int) -> np.ndarray:
    """``n`` decision vectors (n, 12) uniform in the problem's bounds."""
    return np.random.default_rng(seed).uniform(problem.xl, problem.xu, (n, problem.n_var))


@pytest.fixture(scope="module")
def panda() -> TrajectoryProblem:
    problem = problems.get_problem("panda", n_steps=N_STEPS)
    assert isinstance(problem, TrajectoryProblem)
    return problem


@pytest.mark.parametrize("name", ["panda", "panda-shelf"])
def test_registry_builds_the_panda_problems(name: str) -> None:
    problem = problems.get_problem(name)
    assert isinstance(problem, TrajectoryProblem)
    assert (problem.n_var, problem.n_obj, problem.n_ieq_constr) == (12, 3, 5)
    np.testing.assert_allclose(problem.xl[:6], 25 * PANDA_T_FINAL)
    np.testing.assert_allclose(problem.xu[:6], 250 * PANDA_T_FINAL)
    assert len(problem.robot.capsules) == 13
    entry = problems.describe(name)
    assert entry.options["t_final"] == PANDA_T_FINAL
    assert entry.options["joint_limits_deg"] is None  # the URDF's own, asymmetric limits
    # the paper's problems keep three constraints and the paper's defaults
    assert problems.get_problem("paper").n_ieq_constr == 3
    assert problems.describe("paper").options["t_final"] == 40.0


def test_speed_and_torque_constraints_recomputed_from_the_simulation(
    panda: TrajectoryProblem,
) -> None:
    robot = panda.robot
    x = random_x(panda, 40, seed=11)
    g = panda.evaluate(x, return_values_of=["G"])
    # the constraints are real tests: the speed limit binds for some paths, not most
    assert 0 < (g[:, 3] > 0).sum() < 20
    for xi, gi in zip(x[:8], g[:8], strict=True):
        sim = panda.simulate(xi)
        assert sim.q.shape == sim.tau.shape == (N_STEPS + 1, 7)
        assert sim.link_clearance.shape == (N_STEPS + 1, 13)
        np.testing.assert_allclose(sim.G, gi, rtol=1e-8, atol=1e-12)
        speed = (np.abs(sim.qd) / robot.velocity_max).max() - 1
        torque = (np.abs(sim.tau) / robot.effort_max).max() - 1
        np.testing.assert_allclose(sim.G[3:], [speed, torque], rtol=1e-9, atol=1e-12)


def test_simulate_agrees_with_evaluate_on_the_shelf() -> None:
    shelf = problems.get_problem("panda-shelf", n_steps=N_STEPS)
    assert isinstance(shelf, TrajectoryProblem)
    x = random_x(shelf, 6, seed=12)
    f, g = shelf.evaluate(x, return_values_of=["F", "G"])
    for i, xi in enumerate(x):
        sim = shelf.simulate(xi)
        np.testing.assert_allclose(sim.F, f[i], rtol=1e-8, atol=1e-300)
        np.testing.assert_allclose(sim.G, g[i], rtol=1e-8, atol=1e-12)


def test_panda_clearance_matches_brute_force(panda: TrajectoryProblem) -> None:
    """Capsule offsets on the Panda lie off the frame origins, in rotated frames, and the
    hand's capsules hang off joint 7 through two fixed joints: all checked by dense sampling."""
    for xi in random_x(panda, 3, seed=13):
        sim = panda.simulate(xi)
        for n in (0, 40, 80, N_STEPS):
            expected = brute_force_clearance(panda.robot, panda.settings, sim.q[n])
            np.testing.assert_allclose(sim.link_clearance[n], expected, atol=1e-7)


def test_numpy_baseline_matches_casadi_with_five_constraints(panda: TrajectoryProblem) -> None:
    settings = replace(PANDA_SETTINGS, n_steps=N_STEPS)
    x = random_x(panda, 30, seed=14)
    f_ref, g_ref = panda.evaluate(x, return_values_of=["F", "G"])
    f, g = numpy_rollout(panda.robot, settings, x)
    assert g.shape == (30, 5)
    kept = g_ref[:, 1] <= 0  # rows whose IK stays inside the limits (diverged ones run away)
    assert kept.sum() >= 25
    np.testing.assert_allclose(f[kept], f_ref[kept], rtol=1e-9)
    np.testing.assert_allclose(g[kept], g_ref[kept], rtol=1e-9, atol=1e-12)


def test_missing_robot_data_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(name: str) -> None:
        raise importlib.metadata.PackageNotFoundError(name)

    arms.panda_arm.cache_clear()
    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    try:
        with pytest.raises(ValueError, match=r"pip install 'trajbench\[robots\]'"):
            problems.get_problem("panda")
    finally:
        monkeypatch.undo()
        arms.panda_arm.cache_clear()
    assert problems.get_problem("panda", n_steps=N_STEPS).n_ieq_constr == 5


def test_bench_list_shows_the_panda_problems_with_their_options(capsys) -> None:
    from benchmark.cli import main

    assert main(["list", "-v"]) == 0
    out = capsys.readouterr().out
    block = out[out.index("  panda ") :]
    block = block[: block.index("  panda-shelf ")]
    assert "t_final = 1.2" in block and "joint_limits_deg = None" in block
    assert "period_bounds = (30.0, 300.0)" in block


def test_run_keys_pin_the_urdf_and_leave_the_paper_keys_alone() -> None:
    from benchmark.experiments.cells import resolve_cell
    from benchmark.experiments.component import Component
    from benchmark.experiments.config import Experiment

    exp = Experiment(problems=("panda", "paper"))
    panda = resolve_cell(exp, Component.of("panda"), Component.of("nsga2"), 0)
    assert panda.problem.resolved["robot_source"].startswith("panda_collision.urdf sha256:")
    paper = resolve_cell(exp, Component.of("paper"), Component.of("nsga2"), 0)
    assert "robot_source" not in paper.problem.resolved
    assert panda.problem.label == "panda"  # the hash identifies, the label stays readable


def test_trajectory_figure_draws_speed_limits_and_roll_on_the_targets_branch(
    panda: TrajectoryProblem,
) -> None:
    from benchmark.figures.robot import trajectory_figure

    x = random_x(panda, 1, seed=15)[0]
    fig = trajectory_figure(panda, x, "t")
    rate_ax, rpy_ax = fig.axes[1], fig.axes[4]
    limits = sorted({round(abs(ln.get_ydata()[0]), 6) for ln in rate_ax.lines[7:]})
    assert limits == pytest.approx(np.rad2deg([2.175, 2.61]), abs=1e-4)
    roll, roll_target = rpy_ax.lines[0].get_ydata(), rpy_ax.lines[1].get_ydata()
    # the tool points down (roll ±180°): achieved and commanded roll are drawn on one branch
    assert np.abs(np.asarray(roll) - np.asarray(roll_target)).max() < 1.0
