"""The trajectory MOP as a pymoo Problem: registry, evaluation, decoding, faults."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
from pymoo.core.problem import Problem
from scipy.spatial.transform import Rotation

import problems
from algorithms.core.options import declared
from problems.planning import builds, simd, toolchain
from problems.planning.problem import (
    NONFINITE_PENALTY,
    TrajectoryProblem,
    evaluator_options,
)
from problems.planning.settings import PlanningSettings, Sphere
from problems.planning.settings_io import settings_from_options
from problems.robot.kinematics import kinematics_function

N_STEPS = 120  # a coarse grid keeps the default test run fast; conventions do not depend on N


@pytest.fixture(scope="module")
def paper() -> TrajectoryProblem:
    return problems.get_problem("paper", n_steps=N_STEPS)


def random_x(problem: Problem, n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(problem.xl, problem.xu, (n, problem.n_var))


@pytest.mark.parametrize("name", ["paper", "paper-tight"])
def test_registry_builds_the_robot_problems(name: str) -> None:
    problem = problems.get_problem(name)
    assert isinstance(problem, Problem)
    assert (problem.n_var, problem.n_obj, problem.n_ieq_constr) == (12, 3, 3)
    assert problem.n_steps == 400
    np.testing.assert_allclose(problem.xl, [1e3] * 6 + [-np.pi] * 6)
    np.testing.assert_allclose(problem.xu, [1e4] * 6 + [np.pi] * 6)


def test_unknown_names_and_options_list_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown problem 'papr'.*paper"):
        problems.get_problem("papr")
    with pytest.raises(ValueError, match=r"no option.*'nsteps'.*valid options:.*n_steps"):
        problems.get_problem("paper", nsteps=10)
    with pytest.raises(ValueError, match=r"n_steps=0 .*integer in \[4, "):
        problems.get_problem("paper", n_steps=0)
    with pytest.raises(ValueError, match=r"damping"):
        problems.get_problem("paper", damping=-1.0)
    with pytest.raises(ValueError, match=r"obstacles\[0\]"):
        problems.get_problem("paper", obstacles=[(1, 2)])
    with pytest.raises(ValueError, match=r"backend"):
        problems.get_problem("paper", backend="gpu")


def test_every_setting_is_declared_once_and_the_options_derive_from_it() -> None:
    from dataclasses import fields

    names = [f.name for f in declared(PlanningSettings)]
    assert names == [f.name for f in fields(PlanningSettings)]  # no undeclared field
    assert all(f.metadata["help"] for f in declared(PlanningSettings))
    assert "kp:" in (PlanningSettings.__doc__ or "")  # the Attributes section is generated
    for name in ("paper", "panda"):
        options = problems.describe(name).options
        assert list(options) == names + list(evaluator_options())
    assert evaluator_options() == {
        "backend": "auto",
        "threads": None,
        "cache_dir": None,
        "lanes": None,
    }
    assert problems.describe("panda").options["t_final"] == 1.2  # the scene's, not the class's


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("t_final", 0.0, r"t_final=0\.0 is out of range; it must be a finite number > 0"),
        ("kp", -1.0, r"kp=-1\.0 is out of range; it must be a finite number >= 0"),
        ("damping", float("nan"), r"damping=nan is not finite"),
        ("k_null", float("inf"), r"k_null=inf is not finite"),
        ("tol_position", float("inf"), r"tol_position=inf is not finite"),
        ("denominator_eps", 0.0, r"denominator_eps=0\.0 .*> 0; e\.g\. 1e-9"),
        ("orientation_error", "quat", r"orientation_error='quat' .*one of 'vee', 'rotvec'"),
        ("limit_margin", 0.5, r"limit_margin=0\.5 is out of range; .*>= 0 and < 0\.5"),
        ("obstacles", (), r"obstacles=\(\) is not allowed; give at least one Sphere"),
        ("obstacles", (Sphere((0.0, 0.0), 0.1),), r"obstacles\[0\]\.center=.*3 finite numbers"),
        ("start_position", (0.0, 1.0), r"start_position=\(0\.0, 1\.0\) .*3 finite numbers \(m"),
        ("joint_limits_deg", (10.0, -10.0), r"joint_limits_deg=.*q_min < q_max, or None"),
        ("period_bounds", (0.0, 1.0), r"period_bounds=.*periods must be > 0 s"),
        ("phase_bounds", (1.0, 1.0), r"phase_bounds=.*lower < upper"),
    ],
)
def test_invalid_settings_name_the_value_and_the_rule(
    option: str, value: object, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        PlanningSettings(**{option: value})  # type: ignore[arg-type]


def test_options_are_converted_by_their_declared_type() -> None:
    s = settings_from_options(
        {
            "n_steps": 200.0,
            "goal_position": [1, 2, 3],
            "joint_limits_deg": None,
            "obstacles": [[[0, 0, 1], 0.5]],
        }
    )
    assert s.n_steps == 200 and type(s.n_steps) is int
    assert s.goal_position == (1.0, 2.0, 3.0) and s.joint_limits_deg is None
    assert s.obstacles == (Sphere((0.0, 0.0, 1.0), 0.5),)
    with pytest.raises(
        ValueError, match=r"goal_position='abc' is not allowed; .*sequence of numbers"
    ):
        settings_from_options({"goal_position": "abc"})
    with pytest.raises(ValueError, match=r"n_steps=2\.5 is not an integer"):
        settings_from_options({"n_steps": 2.5})


def test_start_pose_must_match_the_home_configuration() -> None:
    with pytest.raises(ValueError, match=r"start pose .* is not the arm's pose at q_init"):
        problems.get_problem("paper", start_position=(0.0, 0.0, 4.6))


def test_evaluate_is_vectorised_and_shaped(paper: TrajectoryProblem) -> None:
    x = random_x(paper, 64, seed=0)
    f, g = paper.evaluate(x, return_values_of=["F", "G"])
    assert f.shape == (64, 3) and g.shape == (64, 3)
    assert np.isfinite(f).all() and np.isfinite(g).all()
    collision_free = g[:, 0] < 0
    assert 0.2 < collision_free.mean() < 0.95  # the landscape is not degenerate (docs/spec.md §9)
    # obt: −λ1·d_min when clear, λ2 when colliding (Eq. 16)
    assert (f[~collision_free, 0] > 10.0).all()
    assert (f[collision_free, 0] < 10.0).all()


def test_wrong_shape_and_bad_periods_name_the_column(paper: TrajectoryProblem) -> None:
    with pytest.raises(ValueError, match=r"shape \(3, 11\).*T_x"):
        paper.evaluate(np.ones((3, 11)))
    x = random_x(paper, 3, seed=1)
    x[1, 4] = 0.0
    with pytest.raises(ValueError, match=r"column 4 \(T_beta\).*period 0\.0"):
        paper.evaluate(x)
    x[1, 4] = np.nan
    with pytest.raises(ValueError, match=r"column 4 \(T_beta\).*non-finite"):
        paper.evaluate(x)


def test_values_outside_the_bounds_are_evaluated_as_given(paper: TrajectoryProblem) -> None:
    x = random_x(paper, 2, seed=2)
    x[0, 0] = 2e4
    x[1, 7] = 5.0
    f = paper.evaluate(x, return_values_of=["F"])
    assert np.isfinite(f).all()


def test_simulate_agrees_with_evaluate(paper: TrajectoryProblem) -> None:
    x = random_x(paper, 12, seed=5)
    f, g = paper.evaluate(x, return_values_of=["F", "G"])
    for i, xi in enumerate(x):
        sim = paper.simulate(xi)
        np.testing.assert_allclose(sim.F, f[i], rtol=1e-8, atol=1e-300)
        np.testing.assert_allclose(sim.G, g[i], rtol=1e-8, atol=1e-12)
        n = N_STEPS + 1
        for name in ("q", "qd", "qdd", "qddd", "tau"):
            assert getattr(sim, name).shape == (n, 7)
        for name in ("ee_position", "ee_rpy", "target_position", "target_rpy"):
            assert getattr(sim, name).shape == (n, 3)
        assert sim.t.shape == (n,) and sim.clearance.shape == (n,)
        assert sim.link_clearance.shape == (n, 4)


def test_objectives_recomputed_from_the_simulation(paper: TrajectoryProblem) -> None:
    settings = paper.settings
    robot = paper.robot
    kin = kinematics_function(robot)
    for xi in random_x(paper, 6, seed=6):
        sim = paper.simulate(xi)
        d_min = sim.clearance.min()
        obt = -settings.penalty_scale_clear * d_min if d_min > 0 else settings.penalty_collision
        f1 = np.abs(sim.qd).sum(axis=1).mean() + obt
        f2 = np.abs(sim.qddd).sum(axis=1).mean()
        f3 = np.trapezoid(((sim.qd * sim.tau) ** 2).sum(axis=1), sim.t)
        np.testing.assert_allclose([f1, f2, f3], sim.F, rtol=1e-10)
        excursion = np.maximum(np.maximum(sim.q - robot.q_max, robot.q_min - sim.q), 0).max()
        rot, pos, _ = (np.array(v) for v in kin(sim.q[-1]))
        pos_err = np.linalg.norm(pos[:, -1] - settings.goal_pose[:3])
        alpha, beta, gamma = settings.goal_pose[3:]
        r_goal = Rotation.from_euler("ZYX", [gamma, beta, alpha]).as_matrix()  # Rz Ry Rx
        m = r_goal @ rot[:, -3:].T
        ang = np.arccos(np.clip((np.trace(m) - 1) / 2, -1, 1))
        tol = np.deg2rad(settings.tol_orientation_deg)
        g3 = max(pos_err - settings.tol_position, settings.tol_position / tol * (ang - tol))
        np.testing.assert_allclose(sim.G, [-d_min, excursion, g3], rtol=1e-7, atol=1e-9)
        # the grid derivatives are consistent with q (Euler: q_{n+1} = q_n + dt q̇_n)
        np.testing.assert_allclose(np.diff(sim.q, axis=0), settings.dt * sim.qd[:-1], atol=1e-12)


def test_achieved_path_tracks_the_target(paper: TrajectoryProblem) -> None:
    xi = np.r_[np.full(6, 5e3), np.full(6, -np.pi / 2)]
    sim = paper.simulate(xi)
    np.testing.assert_allclose(sim.ee_position[0], [-0.5, -0.2, 4.6], atol=1e-12)
    np.testing.assert_allclose(sim.qd[0], 0, atol=1e-12)
    assert np.abs(sim.ee_position - sim.target_position).max() < 5e-3
    assert np.linalg.norm(sim.ee_position[-1] - [-1.5, 1.2, 3.6]) < 1e-3
    np.testing.assert_allclose(np.rad2deg(sim.ee_rpy[-1]), [78, -73, -90], atol=0.1)


def test_compiled_and_virtual_machine_agree() -> None:
    fast = problems.get_problem("paper", n_steps=N_STEPS, backend="compiled")
    vm = problems.get_problem("paper", n_steps=N_STEPS, backend="vm")
    x = random_x(fast, 200, seed=7)
    fc, gc = fast.evaluate(x, return_values_of=["F", "G"])
    fv, gv = vm.evaluate(x, return_values_of=["F", "G"])
    assert fast.evaluator.backend == "compiled" and vm.evaluator.backend == "vm"
    np.testing.assert_allclose(fc, fv, rtol=1e-12)
    np.testing.assert_allclose(gc, gv, rtol=1e-12, atol=1e-15)


def test_no_compiler_falls_back_with_one_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(toolchain, "find_compiler", lambda: None)
    monkeypatch.setattr(simd, "find_cxx_compiler", lambda: None)  # no compiler at all
    monkeypatch.setattr(toolchain, "_WARNED", set())
    # the evaluators this process built with a compiler would be reused: start without them
    monkeypatch.setattr(builds, "_BUILT", {})
    x = random_x(problems.get_problem("paper"), 5, seed=8)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = problems.get_problem("paper", n_steps=N_STEPS)
        fa = a.evaluate(x, return_values_of=["F"])
        b = problems.get_problem("paper", n_steps=N_STEPS)
        b.evaluate(x, return_values_of=["F"])
    messages = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert len(messages) == 1 and "virtual machine" in messages[0]
    assert a.evaluator.backend == "vm"
    with pytest.raises(toolchain.CompilerUnavailable):
        problems.get_problem("paper", n_steps=N_STEPS, backend="compiled").evaluate(x)
    monkeypatch.undo()
    fc = problems.get_problem("paper", n_steps=N_STEPS).evaluate(x, return_values_of=["F"])
    np.testing.assert_allclose(fa, fc, rtol=1e-12)


def test_non_finite_rollouts_become_counted_penalties() -> None:
    # ε so small that a vanishing denominator overflows to inf and the IK produces NaN.
    problem = problems.get_problem("paper", n_steps=N_STEPS, denominator_eps=1e-300)
    x = random_x(problem, 4, seed=9)
    delta = 2 * np.pi * problem.settings.t_final / x[1, 0]
    x[1, 6] = -delta / 2
    raw_f, raw_g = problem.evaluator.evaluate(x)
    assert not np.isfinite(raw_f[1]).all() or not np.isfinite(raw_g[1]).all()
    f, g = problem.evaluate(x, return_values_of=["F", "G"])
    assert np.isfinite(f).all() and np.isfinite(g).all()
    assert (f[1] == NONFINITE_PENALTY).all() and (g[1] == NONFINITE_PENALTY).all()
    assert problem.n_nonfinite == 1 and problem.n_evaluated == 4
    assert problem.simulate(x[1]).F[0] == NONFINITE_PENALTY


def test_pickle_round_trip_evaluates_the_same(paper: TrajectoryProblem) -> None:
    x = random_x(paper, 8, seed=10)
    clone = pickle.loads(pickle.dumps(paper))
    np.testing.assert_array_equal(
        clone.evaluate(x, return_values_of=["F"]), paper.evaluate(x, return_values_of=["F"])
    )


def test_options_change_the_instance() -> None:
    base = problems.get_problem("paper", n_steps=N_STEPS)
    moved = problems.get_problem(
        "paper", n_steps=N_STEPS, obstacles=[{"center": (-0.5, 0.3, 1.25), "radius": 0.3}]
    )
    two = problems.get_problem(
        "paper", n_steps=N_STEPS, obstacles=[((-0.5, 0.3, 1.25), 0.2), ((5.0, 5.0, 5.0), 0.1)]
    )
    x = random_x(base, 16, seed=11)
    g0 = base.evaluate(x, return_values_of=["G"])
    np.testing.assert_allclose(
        moved.evaluate(x, return_values_of=["G"])[:, 0], g0[:, 0] + 0.1, atol=1e-12
    )
    np.testing.assert_allclose(two.evaluate(x, return_values_of=["G"]), g0, atol=1e-12)
