"""The capsule clearance equals a brute-force sampling of every capsule (docs/spec.md §5)."""

from __future__ import annotations

import numpy as np
import pytest

import problems
from problems.robot.kinematics import kinematics_function


def brute_force_clearance(robot, settings, q: np.ndarray, samples: int = 20001) -> np.ndarray:
    """Per link: min over obstacles of (distance to points sampled densely on the segment) − radii,
    with the node spheres of the link included."""
    rot, pos, _ = kinematics_function(robot)(q)
    frames, rots = np.array(pos), np.array(rot)
    # an offset is fixed in its frame, so it turns with it
    nodes = {
        n.name: frames[:, n.frame] + rots[:, 3 * n.frame : 3 * n.frame + 3] @ np.asarray(n.offset)
        for n in robot.nodes
    }
    s = np.linspace(0.0, 1.0, samples)[:, None]
    out = []
    for cap in robot.capsules:
        pts = nodes[cap.start] + s * (nodes[cap.end] - nodes[cap.start])
        best = np.inf
        for obs in settings.obstacles:
            c = np.asarray(obs.center)
            best = min(best, np.linalg.norm(pts - c, axis=1).min() - cap.radius - obs.radius)
            for sph in robot.spheres:
                if sph.link == cap.name:
                    best = min(best, np.linalg.norm(nodes[sph.node] - c) - sph.radius - obs.radius)
        out.append(best)
    return np.array(out)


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
