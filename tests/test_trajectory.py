"""The cosine-polynomial end-effector path meets its boundary conditions (docs/spec.md §3)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from problems.planning.point import target, trajectory_constants
from problems.planning.settings import PlanningSettings


def target_function(settings: PlanningSettings) -> ca.Function:
    """(ξ, t) -> pose (6), rate (6), acceleration (6) with the phase computed directly."""
    xi = ca.SX.sym("xi", 12)
    t = ca.SX.sym("t")
    consts, _ = trajectory_constants(settings, xi)
    theta = consts[2, :].T * t + xi[6:12]
    pose, rate = target(settings, consts, ca.cos(theta), ca.sin(theta))
    accel = ca.jacobian(rate, t)
    return ca.Function("target", [xi, t], [pose, rate, accel, ca.jacobian(pose, t)])


@pytest.fixture(scope="module")
def settings() -> PlanningSettings:
    return PlanningSettings()


def random_xi(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.c_[rng.uniform(1e3, 1e4, (n, 6)), rng.uniform(-np.pi, np.pi, (n, 6))]


def test_boundary_poses_and_rest(settings: PlanningSettings) -> None:
    fn = target_function(settings)
    tf = settings.t_final
    checked = 0
    for xi in random_xi(200, seed=3):
        den = np.cos(2 * np.pi * tf / xi[:6] + xi[6:]) - np.cos(xi[6:])
        if np.min(np.abs(den)) < 1e-6:
            continue  # the ε-guard is active: that path is meant to leave the segment
        checked += 1
        p0, v0, a0, _ = (np.array(v).ravel() for v in fn(xi, 0.0))
        pf, vf, af, _ = (np.array(v).ravel() for v in fn(xi, tf))
        np.testing.assert_allclose(p0, settings.start_pose, atol=1e-12)
        np.testing.assert_allclose(pf, settings.goal_pose, atol=1e-8)
        np.testing.assert_allclose(v0, 0, atol=1e-12)
        np.testing.assert_allclose(a0, 0, atol=1e-12)
        scale = np.abs(settings.goal_pose - settings.start_pose).max()
        np.testing.assert_allclose(vf, 0, atol=1e-9 * scale)
        np.testing.assert_allclose(af, 0, atol=1e-9 * scale)
    assert checked > 150


def test_rate_is_the_time_derivative_of_the_pose(settings: PlanningSettings) -> None:
    fn = target_function(settings)
    for xi in random_xi(20, seed=4):
        for t in (3.0, 17.5, 33.0):
            _, rate, _, dpose = fn(xi, t)
            np.testing.assert_allclose(np.array(rate), np.array(dpose), rtol=1e-10, atol=1e-14)


def test_guarded_denominator_keeps_the_path_finite(settings: PlanningSettings) -> None:
    fn = target_function(settings)
    xi = np.r_[np.full(6, 5e3), np.full(6, -np.pi / 2)]
    delta = 2 * np.pi * settings.t_final / 5e3
    xi[6] = -delta / 2  # cos(δ + φ) − cos φ = 0 exactly for φ = −δ/2
    pose, rate, _, _ = fn(xi, 20.0)
    assert np.isfinite(np.array(pose)).all() and np.isfinite(np.array(rate)).all()
    assert abs(float(pose[0]) - settings.start_pose[0]) > 1.0  # far off the straight segment
