"""The array kernels of ``algorithms.native`` give pymoo's offspring bit for bit and leave the
generator where pymoo leaves it."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from algorithms.native.operators import pm, sbx


def _problem(n_var: int, fixed: int | None = None) -> Problem:
    xl = np.linspace(-2.0, 0.0, n_var)
    xu = xl + np.linspace(0.5, 3.0, n_var)
    if fixed is not None:
        xu[fixed] = xl[fixed]  # a variable with xl == xu is never crossed or mutated
    return Problem(n_var=n_var, n_obj=2, xl=xl, xu=xu)


def _parents(problem: Problem, n_matings: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xl, xu = problem.xl, problem.xu
    x = xl + rng.random((2, n_matings, problem.n_var)) * (xu - xl)
    x[:, :3] = np.where(rng.random((2, 3, problem.n_var)) < 0.5, xl, xu)  # on the bounds
    x[1, 3] = x[0, 3]  # identical parents
    x[1, 4, ::2] = x[0, 4, ::2] + 1e-15  # closer than SBX's eps in half the variables
    return x


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize(
    "crossover",
    [SBX(eta=15, prob=0.9), SBX(eta=3, prob_var=0.9, prob_exch=0.5), SBX(n_offsprings=1)],
)
def test_sbx_equals_pymoo(seed: int, crossover: SBX) -> None:
    problem = _problem(7, fixed=2)
    x = _parents(problem, 40, seed)
    want_rng, got_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    want = crossover._do(problem, x.copy(), random_state=want_rng)
    got = sbx(crossover, problem, x.copy(), got_rng)
    assert got.shape == want.shape
    assert np.array_equal(got, want, equal_nan=True)
    assert got_rng.bit_generator.state == want_rng.bit_generator.state


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("mutation", [PM(eta=20), PM(eta=5, prob_var=0.6), PM(at_least_once=True)])
def test_pm_equals_pymoo(seed: int, mutation: PM) -> None:
    problem = _problem(9, fixed=4)
    x = _parents(problem, 50, seed)[0]
    want_rng, got_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    want = mutation._do(problem, x.copy(), random_state=want_rng)
    got = pm(mutation, problem, x.copy(), got_rng)
    assert np.array_equal(got, want, equal_nan=True)
    assert got_rng.bit_generator.state == want_rng.bit_generator.state


def _crowd(seed: int, n: int, n_var: int) -> np.ndarray:
    """Rows with exact copies, copies shifted by 1e-17 … 1e-15 in one or all coordinates, a
    NaN row and a constant column: every case pymoo's ε = 1e-16 test has to decide."""
    rng = np.random.default_rng(seed)
    x = rng.random((n, n_var))
    x[:, 1] = 0.25
    k = n // 6
    x[k : 2 * k] = x[:k]
    for j, shift in enumerate((1e-17, 5e-17, 1e-16, 2e-16, 1e-15)):
        x[2 * k + j] = x[j]
        x[2 * k + j, j % n_var] += shift
    x[3 * k] = x[0] + 6e-17  # all coordinates: distance above ε although each shift is below
    x[3 * k + 1] = np.nan
    return x


@pytest.mark.parametrize("seed", range(5))
def test_duplicate_elimination_equals_pymoo(seed: int) -> None:
    from pymoo.core.duplicate import DefaultDuplicateElimination
    from pymoo.core.population import Population

    from algorithms.native.ga import eliminate_duplicates

    x = _crowd(seed, 60, 5)
    other = np.vstack([_crowd(seed + 100, 30, 5), x[5:9] + np.array([0, 0, 0, 0, 1e-17])])
    more = x[20:24]
    want = DefaultDuplicateElimination().do(
        Population.new(X=x), Population.new(X=other), Population.new(X=more)
    )
    got = eliminate_duplicates(x, other, more)
    assert np.array_equal(got, want.get("X"), equal_nan=True)
    assert len(got) < len(x) - 10  # the crowd has duplicates to remove


@pytest.mark.parametrize("buffered", [False, True])
@pytest.mark.parametrize("k", [0, 1, 2, 3, 8, 9, 101])
def test_coins_are_pymoo_tie_draws(k: int, buffered: bool) -> None:
    from algorithms.native.ga import coins

    ours, theirs = np.random.default_rng(11), np.random.default_rng(11)
    if buffered:  # a 32-bit half left over in the generator's state
        ours.integers(0, 2)
        theirs.integers(0, 2)
    want = [int(theirs.choice([0, 1])) for _ in range(k)]
    assert coins(ours, k).tolist() == want
    assert ours.bit_generator.state == theirs.bit_generator.state
    assert ours.random() == theirs.random()


def test_check_equal_runs_fails_a_run_that_differs() -> None:
    """The kit's equality check can fail: NSGA-II with another mutation is not pymoo's."""
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from algorithms.native.nsga2 import NSGA2 as Native
    from algorithms.testing import check_equal_runs

    check_equal_runs(lambda: NSGA2(pop_size=20), lambda: Native(pop_size=20), "zdt1", [1], 200)
    with pytest.raises(AssertionError, match=r"zdt1, seed 1: batch 1 differs"):
        check_equal_runs(
            lambda: NSGA2(pop_size=20),
            lambda: Native(pop_size=20, mutation=PM(eta=5)),
            "zdt1",
            [1],
            200,
        )
