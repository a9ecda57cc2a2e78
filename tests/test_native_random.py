"""The array-native random search reproduces the reference ``RandomSearch`` run for run."""

from __future__ import annotations

import numpy as np
import pytest
from moocore import is_nondominated
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

import algorithms
from algorithms.native.random_search import RandomSearch

from .native_runs import assert_same_runs

# unconstrained (2 and 3 objectives) and constrained; budgets that end in a cut iteration.
# OSY's feasible region is small, so its early iterations report the least-violating point.
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_random_equals_reference(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: algorithms.create_reference("random", pop_size=60),
        lambda: RandomSearch(pop_size=60),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


def test_native_random_while_nothing_is_feasible() -> None:
    # one iteration on OSY rarely finds a feasible point: the least-violating one is kept
    assert_same_runs(
        lambda: algorithms.create_reference("random", pop_size=5),
        lambda: RandomSearch(pop_size=5),
        "osy",
        seeds=range(6),
        budget=13,
    )


def test_first_front_is_pymoo_rank_zero() -> None:
    # the archive's filter: rank 0 of pymoo's sorting, duplicates and ties included, in order
    rng = np.random.default_rng(5)
    for n_obj in (2, 3):
        f = np.round(rng.random((400, n_obj)), 1)  # coarse grid: many duplicates and ties
        want = NonDominatedSorting().do(f, only_non_dominated_front=True)
        assert np.array_equal(np.flatnonzero(is_nondominated(f, keep_weakly=True)), want)


def test_native_random_rejects_bad_pop_size() -> None:
    with pytest.raises(ValueError, match="pop_size"):
        RandomSearch(pop_size=0)
