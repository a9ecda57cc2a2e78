"""SMPSO (``algorithms.smpso``): the optimiser contract, the two formulas that constrain the
speed, and (slow) the validation against jMetalPy 1.10.0's SMPSO on ZDT1, ZDT4, DTLZ1, DTLZ2.

The validation table of docs/optimisers.md comes from ``bench validate --normalise front``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

import algorithms
from algorithms.smpso import (
    SMPSOConfig,
    clamp_velocity,
    constriction_coefficient,
    velocity_limit,
)
from algorithms.testing import check_algorithm, check_reproducible_in_fresh_process

BUDGET, POP, SEED = 530, 40, 3


def test_contract() -> None:
    check_algorithm(functools.partial(algorithms.create, "smpso"), budget=BUDGET, pop_size=POP)


def test_same_seed_same_result_in_a_fresh_process() -> None:
    check_reproducible_in_fresh_process(
        "algorithms._builtins:smpso", budget=BUDGET, pop_size=POP, seed=SEED
    )


@pytest.mark.parametrize(
    ("c1", "c2"), [(2.05, 2.05), (2.5, 2.5), (1.5, 2.6), (2.0, 2.0), (1.5, 1.5)]
)
def test_constriction_coefficient_is_the_papers_formula(c1: float, c2: float) -> None:
    phi = c1 + c2
    expected = 2.0 / (2.0 - phi - math.sqrt(phi * phi - 4.0 * phi)) if phi > 4.0 else 1.0
    assert float(constriction_coefficient(c1, c2)) == pytest.approx(expected, rel=1e-15)


def test_constriction_coefficient_values() -> None:
    # Clerc's 2.05 + 2.05 → |χ| = 0.729843788; SMPSO's formula keeps the sign (negative)
    assert float(constriction_coefficient(2.05, 2.05)) == pytest.approx(-0.7298437881, abs=1e-9)
    chi = constriction_coefficient(np.array([1.5, 2.0, 2.5]), np.array([1.5, 2.0, 2.5]))
    assert chi[0] == 1.0 and chi[1] == 1.0
    assert chi[2] == pytest.approx(2.0 / (2.0 - 5.0 - math.sqrt(5.0)), rel=1e-15)
    assert np.all((chi[2] > -1.0) & (chi[2] < 0.0))


def test_velocity_clamp_is_half_the_range() -> None:
    xl, xu = np.array([0.0, -5.0, 2.0]), np.array([1.0, 5.0, 2.0])
    delta = velocity_limit(xl, xu)
    np.testing.assert_array_equal(delta, [0.5, 5.0, 0.0])
    v = np.array([[0.7, -6.0, 1.0], [-0.2, 4.0, -1.0], [-0.9, 5.0, 0.0]])
    np.testing.assert_array_equal(
        clamp_velocity(v, delta), [[0.5, -5.0, 0.0], [-0.2, 4.0, 0.0], [-0.5, 5.0, 0.0]]
    )


def test_velocities_of_a_run_stay_within_the_clamp() -> None:
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    problem = get_problem("zdt4")
    res = minimize(problem, algorithms.create("smpso", pop_size=20), ("n_eval", 400), seed=1)
    delta = (problem.xu - problem.xl) / 2
    assert np.all(np.abs(res.algorithm.velocity) <= delta + 1e-12)
    assert res.algorithm.evaluator.n_eval == 400


def test_pymoo_flow_draws_the_same_run_as_the_array_flow() -> None:
    from pymoo.core.evaluator import Evaluator
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    problem = get_problem("tnk")
    arrays = minimize(problem, algorithms.create("smpso", pop_size=20), ("n_eval", 410), seed=2)
    algo = algorithms.create("smpso", pop_size=20)
    algo.evaluator = Evaluator()
    pymoo_flow = minimize(problem, algo, ("n_eval", 410), seed=2)
    np.testing.assert_array_equal(arrays.F, pymoo_flow.F)
    assert pymoo_flow.algorithm.evaluator.n_eval == 410


def test_archive_constrained_dominance_duplicates_and_capacity() -> None:
    from algorithms.smpso import CrowdingArchive

    arc = CrowdingArchive(3)
    x = np.zeros((1, 1))
    # infeasible only: the smaller violation dominates
    arc.update(
        np.zeros((2, 1)), np.array([[0.0, 0.0], [1.0, 1.0]]), np.zeros((2, 0)), np.array([2.0, 1.0])
    )
    np.testing.assert_array_equal(arc.cv, [1.0])
    # a feasible point removes every infeasible member; its duplicate is rejected
    arc.update(np.zeros((2, 1)), np.array([[0.5, 0.5], [0.5, 0.5]]), np.zeros((2, 0)), np.zeros(2))
    np.testing.assert_array_equal(arc.f, [[0.5, 0.5]])
    # five mutually non-dominated points into capacity 3: the extremes stay, the most crowded goes
    f = np.array([[0.0, 1.0], [0.1, 0.9], [0.2, 0.8], [1.0, 0.0], [0.55, 0.45]])
    arc.update(np.repeat(x, 5, axis=0), f, np.zeros((5, 0)), np.zeros(5))
    assert len(arc) == 3
    assert {tuple(r) for r in arc.f} >= {(0.0, 1.0), (1.0, 0.0)}
    assert np.isinf(arc.crowding).sum() == 2


def test_every_sixth_particle_is_mutated(monkeypatch: pytest.MonkeyPatch) -> None:
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    import algorithms.smpso.algorithm as module

    sizes: list[int] = []

    def spy(
        mutation: object, problem: object, x: np.ndarray, rng: np.random.Generator
    ) -> np.ndarray:
        sizes.append(len(x))
        return x

    monkeypatch.setattr(module, "pm", spy)
    minimize(get_problem("zdt1"), algorithms.create("smpso", pop_size=13), ("n_eval", 39), seed=1)
    assert sizes == [3, 3]  # particles 0, 6 and 12 of 13, in each of the two flights


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"c1_min": 3.0, "c1_max": 2.0}, r"c1_min=3\.0 exceeds c1_max=2\.0"),
        ({"inertia": 1.5}, r"inertia"),
        ({"archive_size": 0}, r"archive_size"),
        ({"pbest": "best"}, r"pbest"),
        ({"mutation_every": 0}, r"mutation_every"),
    ],
)
def test_invalid_options_name_the_value(options: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        algorithms.create("smpso", **options)
    with pytest.raises(ValueError, match=match):
        SMPSOConfig(**options)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# validation (slow): `bench validate --normalise front` (swarm 100, archive 100, 25,000
# evaluations, seeds 1..5, hypervolume of the reported front normalised by the analytic front's
# ideal and nadir, reference point 1.1) against jMetalPy's SMPSO measured under the same protocol


@pytest.mark.slow
@pytest.mark.parametrize("problem", ["zdt4", "dtlz1"])
def test_smpso_matches_jmetalpy_and_beats_mopso(problem: str) -> None:
    from benchmark.measure.validation import JMETALPY_SMPSO, validate

    hv = validate(["smpso", "mopso"], [problem], seeds=5, normalise="front")
    ours, mopso = hv[("smpso", problem)], hv[("mopso", problem)]
    q1, ref, q3 = np.percentile(JMETALPY_SMPSO[problem], [25, 50, 75])
    # within jMetalPy's seed noise: its IQR (at least 0.001)
    assert abs(float(np.median(ours)) - ref) <= max(q3 - q1, 0.001), (problem, ours)
    assert np.median(ours) > np.median(mopso) + 0.1, (problem, ours, mopso)
