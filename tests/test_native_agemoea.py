"""The array-native AGE-MOEA reproduces pymoo's AGE-MOEA run for run."""

from __future__ import annotations

import numpy as np
import pytest

from algorithms import _peers
from algorithms.native.agemoea import AGEMOEA, survival_score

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


def test_survival_score_equals_pymoo() -> None:
    """The rewritten survival score gives pymoo's scores, p and normalisation to the bit, on
    fronts of every shape the survival meets (fewer members than objectives, duplicates,
    convex, concave and linear fronts)."""
    from pymoo.algorithms.moo.age import AGEMOEASurvival  # numba: imported when run

    reference = AGEMOEASurvival()
    for case in range(120):
        rng = np.random.default_rng(case)
        n, m = int(rng.integers(2, 5)), int(rng.integers(1, 160))
        f = rng.random((m, n)) ** rng.uniform(0.2, 5)
        if case % 3 == 0:
            f /= np.linalg.norm(f, axis=1)[:, None]
        if case % 4 == 0:
            f[rng.random(m) < 0.2] = f[0]
        f = f * rng.uniform(0.5, 100, n) + rng.uniform(-3, 3, n)
        ideal = f.min(axis=0)
        want = reference.survival_score(f.copy(), ideal)
        got = survival_score(f.copy(), ideal)
        assert np.array_equal(got[0], want[0]), case
        assert got[1] == want[1] and type(got[1]) is type(want[1]), case
        assert np.array_equal(got[2], want[2]), case
