"""The array-native MOEA/D reproduces the reference ``ConstrainedParallelMOEAD`` run for run."""

from __future__ import annotations

import pytest

from algorithms import _builtins
from algorithms.native.moead import MOEAD

from .native_runs import assert_same_runs

# two and three objectives (Tchebycheff, PBI), three constrained problems; budgets that end
# in a cut generation
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_moead_equals_reference(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: _builtins.moead(pop_size=60, n_neighbors=10, prob_neighbor_mating=0.7),
        lambda: MOEAD(pop_size=60, n_neighbors=10, prob_neighbor_mating=0.7),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


def test_native_moead_defaults_equal_reference() -> None:
    assert_same_runs(lambda: _builtins.moead(), lambda: MOEAD(), "dtlz2", seeds=(3,), budget=1500)
