"""Segment–segment distance (the capsule–capsule clearance's core) against brute-force
sampling of both segments: never above the sampled minimum, and below it by no more than the
sampling step allows."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from problems.planning.geometry import capsule_clearance, closest_parameters, segment_distance

_P = [ca.SX.sym(n, 3) for n in ("p0", "p1", "q0", "q1")]
DISTANCE = ca.Function("d", _P, [segment_distance(*_P)])
PARAMS = ca.Function("st", _P, list(closest_parameters(*_P)))
STEPS = 801


def brute_force(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> float:
    u = np.linspace(0.0, 1.0, STEPS)
    a = p0 + u[:, None] * (p1 - p0)
    b = q0 + u[:, None] * (q1 - q0)
    return float(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)))


def _cases() -> list[tuple[str, tuple[np.ndarray, ...]]]:
    rng = np.random.default_rng(7)
    out = [(f"random {i}", tuple(rng.normal(size=(4, 3)))) for i in range(40)]
    p0, p1 = np.zeros(3), np.array([1.0, 0.0, 0.0])
    out += [
        ("parallel, overlapping", (p0, p1, np.array([0.5, 1.0, 0.0]), np.array([2.0, 1.0, 0.0]))),
        ("parallel, apart", (p0, p1, np.array([2.0, 1.0, 0.0]), np.array([3.0, 1.0, 0.0]))),
        ("antiparallel", (p0, p1, np.array([3.0, 0.5, 0.0]), np.array([-1.0, 0.5, 0.0]))),
        ("collinear, apart", (p0, p1, np.array([2.0, 0.0, 0.0]), np.array([3.0, 0.0, 0.0]))),
        ("crossing", (p0, p1, np.array([0.5, -1.0, 0.0]), np.array([0.5, 1.0, 0.0]))),
        ("skew", (p0, p1, np.array([0.3, -1.0, 0.2]), np.array([0.3, 1.0, 0.2]))),
        ("p a point", (np.array([0.2, 0.3, 0.1]),) * 2 + (p0, p1)),
        ("q a point", (p0, p1) + (np.array([1.5, 0.3, 0.0]),) * 2),
        ("both points", (np.array([0.0, 1.0, 0.0]),) * 2 + (np.array([1.0, 2.0, 2.0]),) * 2),
        ("shared end", (p0, p1, p1, np.array([1.0, 1.0, 0.0]))),
    ]
    return out


@pytest.mark.parametrize(("label", "segments"), _cases(), ids=[c[0] for c in _cases()])
def test_segment_distance_matches_brute_force(label: str, segments: tuple[np.ndarray, ...]) -> None:
    got = float(DISTANCE(*segments))
    sampled = brute_force(*segments)
    step = (
        np.linalg.norm(segments[1] - segments[0]) + np.linalg.norm(segments[3] - segments[2])
    ) / (STEPS - 1)
    assert np.isfinite(got)
    assert got <= sampled + 1e-12, label  # an exact minimum is never above a sampled one
    assert sampled - got <= step, label  # and the sampling misses it by at most one step
    s, t = (float(v) for v in PARAMS(*segments))
    assert 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0


def test_capsule_clearance_subtracts_both_radii_and_is_one_graph() -> None:
    args = [
        np.zeros(3),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.5, 1.0, 0.0]),
        np.array([0.5, 2.0, 0.0]),
    ]
    clearance = ca.Function("c", _P, [capsule_clearance(_P[0], _P[1], 0.1, _P[2], _P[3], 0.25)])
    assert float(clearance(*args)) == pytest.approx(1.0 - 0.35, abs=1e-15)
    # the same expression evaluated through CasADi's VM and its SX graph agree exactly
    mapped = clearance.map(4)
    batch = [np.tile(a[:, None], (1, 4)) for a in args]
    np.testing.assert_array_equal(np.asarray(mapped(*batch)).ravel(), float(clearance(*args)))
