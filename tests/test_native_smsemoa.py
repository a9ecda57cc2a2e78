"""The array-native SMS-EMOA reproduces pymoo's SMS-EMOA run for run."""

from __future__ import annotations

import numpy as np
import pytest
from moocore import hv_contributions

from algorithms import _peers
from algorithms.native.smsemoa import SMSEMOA, least_contributor_removal

from .native_runs import assert_same_runs

# two and three objectives, three constrained problems; budgets that end in a cut generation
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_smsemoa_equals_pymoo(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: _peers.SMSEMOA(pop_size=60),
        lambda: SMSEMOA(pop_size=60),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


def test_native_smsemoa_equals_pymoo_with_fewer_offspring() -> None:
    assert_same_runs(
        lambda: _peers.SMSEMOA(pop_size=40, n_offsprings=7),
        lambda: SMSEMOA(pop_size=40, n_offsprings=7),
        "dtlz2",
        seeds=(3,),
        budget=1004,
    )


def test_least_contributor_removal_follows_np_delete() -> None:
    rng = np.random.default_rng(5)
    f = rng.random((40, 3))
    f /= np.linalg.norm(f, axis=1, keepdims=True)  # mutually non-dominated
    ref = np.full(3, 11.0)
    before = f.copy()
    keep = least_contributor_removal(f, ref, 15)
    points, rows = f.copy(), np.arange(len(f))
    for _ in range(15):
        i = hv_contributions(points, ref=ref).argmin()
        points, rows = np.delete(points, i, axis=0), np.delete(rows, i)
    assert np.array_equal(keep, rows)
    assert np.array_equal(f, before)
