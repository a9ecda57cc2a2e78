"""The array-native AGE-MOEA reproduces pymoo's AGE-MOEA run for run."""

from __future__ import annotations

import pytest

from algorithms import _peers
from algorithms.native.agemoea import AGEMOEA

from .native_runs import assert_same_runs

# two and three objectives, three constrained problems; budgets that end in a cut generation
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_agemoea_equals_pymoo(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: _peers.agemoea_class()(pop_size=60),
        lambda: AGEMOEA(pop_size=60),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )
