"""The link clearance equals a brute-force sampling of every capsule (docs/spec.md §5), for
sphere and capsule obstacles; a scene with capsules gives the same bits on every path."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import problems
from problems.planning.compiled import BatchEvaluator
from problems.planning.point import clearances
from problems.planning.rollout import build_rollout
from problems.planning.settings import CapsuleObstacle, PlanningSettings, Sphere
from problems.robot.arms import panda_arm, paper_arm
from problems.robot.kinematics import forward_kinematics, kinematics_function, node_positions
from problems.robot.trig import sincos_for
from tests.test_simd import AVAILABLE, same_bits

#: samples per axis of the brute force: a link's and a capsule obstacle's (h = 1/(K − 1))
SAMPLES = 2001


def _nodes(robot, q: np.ndarray) -> dict[str, np.ndarray]:
    rot, pos, _ = kinematics_function(robot)(q)
    frames, rots = np.array(pos), np.array(rot)
    # an offset is fixed in its frame, so it turns with it
    return {
        n.name: frames[:, n.frame] + rots[:, 3 * n.frame : 3 * n.frame + 3] @ np.asarray(n.offset)
        for n in robot.nodes
    }


def _axis_points(start: np.ndarray, end: np.ndarray, samples: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, samples)[:, None]
    return start + s * (end - start)


def _min_distance(p: np.ndarray, q: np.ndarray) -> float:
    """min over the rows of p (K, 3) and q (L, 3) of ‖p_k − q_l‖ (by the Gram form, whose
    cancellation costs ~1e-8 m near contact, far below the sampling bound)."""
    sq = (p * p).sum(1)[:, None] + (q * q).sum(1)[None, :] - 2.0 * p @ q.T
    return float(np.sqrt(max(sq.min(), 0.0)))


def brute_force_clearance(
    robot, settings, q: np.ndarray, samples: int = 20001, obstacle_samples: int = SAMPLES
) -> np.ndarray:
    """Per link: min over obstacles of (distance of points sampled densely on the link's
    segment to the obstacle: its centre, or points sampled densely on its axis) − radii, with
    the node spheres of the link included."""
    nodes = _nodes(robot, q)
    out = []
    for cap in robot.capsules:
        pts = _axis_points(nodes[cap.start], nodes[cap.end], samples)
        best = np.inf
        for obs in settings.obstacles:
            if isinstance(obs, Sphere):
                axis = np.asarray(obs.center, dtype=float)[None, :]
            else:
                axis = _axis_points(np.asarray(obs.start), np.asarray(obs.end), obstacle_samples)
            best = min(best, _min_distance(pts, axis) - cap.radius - obs.radius)
            for sph in robot.spheres:
                if sph.link == cap.name:
                    best = min(
                        best,
                        _min_distance(nodes[sph.node][None, :], axis) - sph.radius - obs.radius,
                    )
        out.append(best)
    return np.array(out)


def sampling_bound(robot, settings, q: np.ndarray, samples: int) -> np.ndarray:
    """Per link, how far a sampled minimum can lie above the true one: the distance is
    Lipschitz in the two axis parameters with constants ‖link‖ and ‖axis‖, and the optimum is
    within h/2 of a sample in each (h = 1/(samples − 1))."""
    nodes = _nodes(robot, q)
    longest_obstacle = max(
        np.linalg.norm(np.subtract(o.end, o.start)) if isinstance(o, CapsuleObstacle) else 0.0
        for o in settings.obstacles
    )
    half = 0.5 / (samples - 1)
    return np.array(
        [
            half * (np.linalg.norm(nodes[c.end] - nodes[c.start]) + longest_obstacle)
            for c in robot.capsules
        ]
    )


@pytest.mark.parametrize(
    "obstacle", [((-0.5, 0.3, 1.25), 0.2), ((0.0, 0.0, -1.0), 0.3), ((-1.0, 0.5, 4.0), 0.1)]
)
def test_link_clearance_matches_brute_force(obstacle) -> None:
    # Obstacles near the boom, below the base (foot clamped to λ = 0) and near the tool.
    problem = problems.get_problem("paper", n_steps=60, obstacles=[obstacle])
    rng = np.random.default_rng(12)
    x = rng.uniform(problem.xl, problem.xu, (4, 12))
    for xi in x:
        sim = problem.simulate(xi)
        for n in range(0, 61, 15):
            expected = brute_force_clearance(problem.robot, problem.settings, sim.q[n])
            # sampling error of a segment of ≤ 2.2 m at 20001 points is < 1e-8 m
            np.testing.assert_allclose(sim.link_clearance[n], expected, atol=1e-7)
        assert sim.G[0] == pytest.approx(-sim.clearance.min(), abs=1e-15)


def random_capsules(robot, q: np.ndarray, rng: np.random.Generator, scale: float) -> list:
    """Capsule obstacles near the arm at ``q``: through a random point near a random link,
    in a random direction, some parallel to the link, one of zero length (``scale``: the
    arm's size, m)."""
    nodes = _nodes(robot, q)
    out = []
    for k in range(4):
        cap = robot.capsules[rng.integers(len(robot.capsules))]
        a, b = nodes[cap.start], nodes[cap.end]
        mid = a + rng.uniform(-0.3, 1.3) * (b - a) + rng.normal(0, 0.15 * scale, 3)
        direction = rng.normal(size=3) if k != 1 or np.allclose(a, b) else b - a  # parallel
        direction *= rng.uniform(0.05, 0.8) * scale / np.linalg.norm(direction)
        start, end = (mid, mid) if k == 3 else (mid - direction, mid + direction * rng.uniform())
        radius = float(rng.uniform(0.0, 0.05 * scale))
        out.append(CapsuleObstacle(tuple(start), tuple(end), radius))  # type: ignore[arg-type]
    return out


@pytest.mark.parametrize(("arm", "scale"), [("paper", 2.0), ("panda", 0.4)])
def test_capsule_clearance_matches_brute_force(arm: str, scale: float) -> None:
    robot = paper_arm("paper") if arm == "paper" else panda_arm()
    rng = np.random.default_rng(21)
    q_sym = ca.SX.sym("q", robot.n_joints)
    for trial in range(3):
        q = rng.uniform(robot.q_min, robot.q_max)
        obstacles = (*random_capsules(robot, q, rng, scale), Sphere((0.1, 0.2, 0.3), 0.05))
        settings = replace(PlanningSettings(), obstacles=obstacles)
        nodes = node_positions(robot, forward_kinematics(robot, q_sym, sincos_for(2)))
        graph = ca.Function("c", [q_sym], [clearances(robot, settings, nodes)])
        value = np.array(graph(q)).ravel()
        expected = brute_force_clearance(robot, settings, q, SAMPLES, SAMPLES)
        bound = sampling_bound(robot, settings, q, SAMPLES)
        # the graph's value is the exact minimum: never above any sampled pair (up to the
        # 1e-8 m of the Gram form and the libm/in-graph trig of the kinematics), and below the
        # sampled minimum by at most the Lipschitz bound of the sampling
        assert (value <= expected + 1e-7).all(), (trial, value - expected)
        assert (value >= expected - bound - 1e-7).all(), (trial, expected - value, bound)
        # the graph is not trivially low: most links lie much closer than the bound allows
        assert np.median(np.abs(value - expected)) < 1e-4 * scale


def capsule_scene(name: str) -> dict:
    """Options of a scene of ``name``'s arm with two capsules (one crossing the straight path's
    neighbourhood, one of zero length) and a sphere."""
    if name == "paper":
        obstacles = [
            {"start": [-0.9, 0.1, 1.0], "end": [-0.2, 0.5, 1.6], "radius": 0.1},
            {"center": [-0.5, 0.3, 1.25], "radius": 0.15},
            {"start": [-1.2, 1.0, 3.5], "end": [-1.2, 1.0, 3.5], "radius": 0.05},
        ]
    else:
        obstacles = [
            {"start": [0.2, 0.3, 0.2], "end": [0.5, 0.3, 0.2], "radius": 0.02},
            {"center": [0.365, 0.229, 0.316], "radius": 0.047},
            {"start": [0.3, 0.6, 0.5], "end": [0.3, 0.6, 0.5], "radius": 0.03},
        ]
    return {"n_steps": 24, "obstacles": obstacles}


@pytest.mark.parametrize("name", ["paper", "panda"])
def test_capsule_scene_is_bit_identical_on_every_path(name: str, tmp_path: Path) -> None:
    problem = problems.get_problem(name, **capsule_scene(name))
    rollout = build_rollout(problem.robot, problem.settings).function
    rng = np.random.default_rng(5)
    x = rng.uniform(problem.xl, problem.xu, (21, 12))
    x[-1, 3] = np.nan  # a non-finite row among the regular ones
    vm = BatchEvaluator(rollout, "vm", 2).evaluate(x)
    scalar = BatchEvaluator(rollout, "compiled", 2, tmp_path, lanes=1).evaluate(x)
    assert np.isfinite(vm[0][:-1]).all()
    g1 = vm[1][:-1, 0]
    assert (g1 > 0).any() and (g1 < 0).any()  # the capsules are hit by some paths, not all
    for a, b in zip(vm, scalar, strict=True):
        assert same_bits(a, b).all()
    for lanes in AVAILABLE:
        vector = BatchEvaluator(rollout, "compiled", 2, tmp_path, lanes=lanes).evaluate(x)
        for a, b in zip(vector, scalar, strict=True):
            assert same_bits(a, b).all(), lanes
