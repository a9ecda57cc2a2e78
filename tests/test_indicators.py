"""Indicators against the spec's worked examples, published constants and independent code."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from pymoo.indicators.igd_plus import IGDPlus
from pymoo.problems import get_problem

from benchmark.analysis.indicators import (
    generalized_spread,
    hypervolume,
    igd_plus,
    normalize,
    spacing,
    spread,
)

REF = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
S1 = np.array([[0.1, 0.9], [0.5, 0.5], [0.8, 0.2]])
S2 = np.array([[0.0, 1.0], [0.25, 0.75], [0.5, 0.5], [1.0, 0.0]])


def test_spec_worked_examples() -> None:
    assert spread(S1, REF) == pytest.approx(0.4, abs=1e-15)
    assert generalized_spread(S1, REF) == pytest.approx(1 / 3, abs=1e-15)
    assert spacing(S1) == pytest.approx(0.115470053837925, abs=1e-15)
    assert spread(S2, REF) == pytest.approx(1 / 3, abs=1e-15)
    assert generalized_spread(S2, REF) == pytest.approx(0.3, abs=1e-15)
    assert spacing(S2) == pytest.approx(0.25, abs=1e-15)


def test_spread_does_not_depend_on_order_or_duplicates() -> None:
    shuffled = S1[[2, 0, 1]]
    assert spread(shuffled, REF) == spread(S1, REF)
    assert generalized_spread(np.vstack([S1, S1[:1]]), REF) == pytest.approx(1 / 3)
    assert np.isnan(generalized_spread(S1[:1], REF))
    with pytest.raises(ValueError, match="two objectives"):
        spread(np.ones((3, 3)), np.ones((3, 3)))


def test_pymoo_documentation_constants() -> None:
    pf = get_problem("zdt1").pareto_front()
    a = pf[::10] * 1.1
    assert igd_plus(a, pf) == pytest.approx(0.06466828842775944, rel=1e-12)
    assert hypervolume(a, np.array([1.2, 1.2])) == pytest.approx(0.9631646448182306, rel=1e-12)
    assert igd_plus(a, pf) == pytest.approx(IGDPlus(pf)(a), rel=1e-12)


def slicing_hypervolume(f: np.ndarray, ref: np.ndarray) -> float:
    """Independent exact HV by inclusion–exclusion over the boxes (small sets only)."""
    boxes = [np.minimum(p, ref) for p in f if (p < ref).all()]
    total = 0.0
    for k in range(1, len(boxes) + 1):
        for combo in itertools.combinations(boxes, k):
            corner = np.max(combo, axis=0)
            total += (-1) ** (k + 1) * np.prod(np.maximum(ref - corner, 0))
    return float(total)


@pytest.mark.parametrize("m", [2, 3, 4])
def test_hypervolume_matches_an_independent_computation(m: int) -> None:
    rng = np.random.default_rng(m)
    for _ in range(5):
        f = rng.random((8, m))
        ref = np.full(m, 1.1)
        assert hypervolume(f, ref) == pytest.approx(slicing_hypervolume(f, ref), rel=1e-12)
    assert hypervolume(np.empty((0, m)), np.ones(m)) == 0.0
    assert hypervolume(np.full((1, m), 2.0), np.ones(m)) == 0.0  # outside the box


def test_igd_plus_by_definition() -> None:
    rng = np.random.default_rng(7)
    f, r = rng.random((20, 3)), rng.random((30, 3))
    expected = np.mean([np.min(np.linalg.norm(np.maximum(f - z, 0), axis=1)) for z in r])
    assert igd_plus(f, r) == pytest.approx(expected, rel=1e-12)


def test_normalize() -> None:
    f = np.array([[1.0, 10.0], [3.0, 10.0]])
    np.testing.assert_allclose(normalize(f, [1.0, 10.0], [3.0, 10.0]), [[0, 0], [1, 0]])


@pytest.mark.parametrize(
    "front",
    [np.array([[0.5, 0.5]]), np.array([[0.2, 0.8]] * 4), np.array([[0.0, 1.0], [0.0, 1.0]])],
    ids=["one point", "duplicates of one point", "duplicates of a reference extreme"],
)
def test_both_spreads_are_undefined_without_two_distinct_points(front: np.ndarray) -> None:
    # no gap (Δ) or neighbour distance (Δ*) exists; Δ used to return 1.0 or 0.0 here
    assert np.isnan(spread(front, REF))
    assert np.isnan(generalized_spread(front, REF))


def test_spread_of_two_points_is_defined() -> None:
    # one gap of length sqrt(2); d_f = d_l = 0 -> (0 + 0 + 0) / (0 + 0 + sqrt(2)) = 0
    assert spread(np.array([[0.0, 1.0], [1.0, 0.0]]), REF) == 0.0
    # d_f = |(0.5, 0.5) − (0, 1)| = sqrt(0.5), d_l = 0, one gap sqrt(0.5), no deviation
    # -> sqrt(0.5) / (sqrt(0.5) + sqrt(0.5)) = 0.5
    assert spread(np.array([[0.5, 0.5], [1.0, 0.0]]), REF) == pytest.approx(0.5)


# --- COCO's normalisation: the hypervolume at the nadir, or minus the distance to it --------


def test_quality_is_the_volume_inside_and_minus_the_distance_outside() -> None:
    from benchmark.analysis.indicators import hypervolume_or_distance
    from benchmark.indicators import normalised_hypervolume

    one = np.ones(2)
    assert hypervolume_or_distance(np.array([[0.5, 0.5]]), one) == 0.25
    assert hypervolume_or_distance(np.array([[1.5, 0.5]]), one) == -0.5
    assert hypervolume_or_distance(np.array([[1.5, 1.5]]), one) == pytest.approx(-(0.5**0.5))
    # the closest point counts, however far the others are
    far = np.array([[4.0, 0.0], [1.0, 1.3], [0.2, 3.0]])
    assert hypervolume_or_distance(far, one) == pytest.approx(-0.3, abs=1e-15)
    # one point inside: the volume of the points inside only, the others add nothing
    mixed = np.array([[0.5, 0.5], [1.5, 0.0], [0.0, 2.0]])
    assert hypervolume_or_distance(mixed, one) == 0.25
    # on the boundary: distance 0 and volume 0, so the value is continuous there
    assert hypervolume_or_distance(np.array([[1.0, 0.5]]), one) == 0.0
    # a point better than the ideal in one objective is not pushed away by it
    assert hypervolume_or_distance(np.array([[-0.5, 1.2]]), one) == pytest.approx(-0.2)
    assert normalised_hypervolume(np.empty((0, 2))) == -np.inf  # no feasible point: the worst
    with pytest.raises(ValueError, match="empty set"):
        hypervolume_or_distance(np.empty((0, 2)), one)


def test_quality_never_decreases_as_points_are_added() -> None:
    from benchmark.analysis.indicators import hypervolume_or_distance

    rng = np.random.default_rng(11)
    for m in (2, 3):
        points = rng.uniform(0.0, 3.0, size=(200, m)) ** 2 / 3
        points[0] = 2.0  # the first point outside
        values = [hypervolume_or_distance(points[: k + 1], np.ones(m)) for k in range(200)]
        assert np.all(np.diff(values) >= -1e-15)
        assert values[0] < 0 < values[-1] <= 1.0
