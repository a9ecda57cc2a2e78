"""The array-native SPEA2 reproduces pymoo's SPEA2 run for run."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.moo.spea2 import SPEA2Survival as PymooSurvival
from pymoo.algorithms.moo.spea2 import _truncation_candidate
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.util.dominator import Dominator
from pymoo.util.misc import vectorized_cdist

from algorithms import _peers
from algorithms.native.pop import Pop
from algorithms.native.spea2 import (
    SPEA2,
    SPEA2Survival,
    _column_order_squares,
    _scipy_sums_in_column_order,
    domination,
    pairwise_distances,
    row_order,
    squared_distances,
    truncate,
)

from .native_runs import assert_same_runs

# two and three objectives, three constrained problems; budgets that end in a cut generation
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_spea2_equals_pymoo(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: _peers.SPEA2(pop_size=60),
        lambda: SPEA2(pop_size=60),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


def test_native_spea2_equals_pymoo_with_fewer_offspring() -> None:
    assert_same_runs(
        lambda: _peers.SPEA2(pop_size=40, n_offsprings=7),
        lambda: SPEA2(pop_size=40, n_offsprings=7),
        "dtlz2",
        seeds=(3,),
        budget=1004,
    )


@pytest.mark.parametrize("n_obj", [1, 2, 3, 5, 9])
def test_distances_and_domination_are_pymoo_s(n_obj: int) -> None:
    rng = np.random.default_rng(n_obj)
    a = rng.random((50, n_obj)) * rng.random(n_obj) * 100
    a[::7] = np.round(a[::7])  # some equal coordinates
    b = rng.random((13, n_obj))
    assert np.array_equal(pairwise_distances(a, b), vectorized_cdist(a, b))
    assert np.array_equal(pairwise_distances(a, a), vectorized_cdist(a, a))
    assert np.array_equal(domination(a), Dominator.calc_domination_matrix(a) == 1)


def test_scipy_squares_in_numpy_s_order() -> None:
    assert _scipy_sums_in_column_order()
    rng = np.random.default_rng(4)
    for m in range(1, 8):
        a, b = rng.normal(size=(300, m)), rng.normal(size=(200, m)) * 1e3
        assert np.array_equal(squared_distances(a, b), _column_order_squares(a, b))


def _pymoo_truncation(dists: np.ndarray, n_keep: int) -> list[int]:
    kept = list(range(len(dists)))
    while len(kept) > n_keep:
        i = _truncation_candidate(dists, kept)
        kept = [kept[j] for j in range(len(kept)) if j != i]
    return kept


@pytest.mark.parametrize("seed", range(9))
def test_truncation_removes_what_pymoo_removes(seed: int) -> None:
    rng = np.random.default_rng(seed)
    # a lattice has many exactly equal distances: ties at every depth; repeated points have
    # equal rows to the end
    f = rng.integers(0, 6, size=(70, 3)).astype(float) if seed % 3 else rng.random((70, 3))
    if seed % 3 == 1:
        f = np.unique(f, axis=0)
    d = vectorized_cdist(f, f, fill_diag_with_inf=True)
    squared = squared_distances(f, f)
    np.fill_diagonal(squared, np.inf)
    for n_keep in (1, 10, len(f) // 2, len(f) - 1):
        assert truncate(squared, n_keep).tolist() == _pymoo_truncation(d, n_keep)


@pytest.mark.parametrize("normalize", [False, True])
@pytest.mark.parametrize("seed", range(8))
def test_survival_equals_pymoo(seed: int, normalize: bool) -> None:
    # coarse values: many ties in distances, so the truncation's tie rules decide; the
    # normalisation's state carries over from call to call
    rng = np.random.default_rng(seed)
    problem = Problem(n_var=1, n_obj=3)
    ours, theirs = SPEA2Survival(normalize=normalize), PymooSurvival(normalize=normalize)
    for n_survive in (10, 50, 100):
        f = np.round(rng.random((120, 3)), 1 if seed % 2 else 3)
        f[:40] /= np.linalg.norm(f[:40], axis=1, keepdims=True) + 1e-9  # a large first front
        pop = Pop(np.zeros((len(f), 1)), f, np.zeros((len(f), 0)), np.zeros(len(f)))
        got = ours.do(problem, pop, n_survive, rng)
        want = theirs.do(problem, Population.new(F=f), n_survive=n_survive)
        assert np.array_equal(got.F, want.get("F"))
        for key in ("SPEA_F", "SPEA_R", "SPEA_D"):
            assert np.array_equal(got.data[key], want.get(key)), key


@pytest.mark.parametrize("seed", range(6))
def test_row_order_sorts_rows(seed: int) -> None:
    # values a few ulps apart (packing the column could misorder them), exact ties, ∞
    rng = np.random.default_rng(seed)
    m = 90
    base = rng.random((m, m)) * 10.0 ** rng.integers(-3, 3)
    near = np.nextafter(base, np.inf) if seed % 2 else base
    squared = np.where(rng.random((m, m)) < 0.3, near, base)
    squared[:, ::9] = np.round(squared[:, ::9], 1)
    squared[rng.random((m, m)) < 0.02] = np.inf
    np.fill_diagonal(squared, np.inf)
    cols = row_order(squared)
    assert np.array_equal(np.sort(cols, axis=1), np.tile(np.arange(m), (m, 1)))
    assert np.array_equal(np.take_along_axis(squared, cols, axis=1), np.sort(squared, axis=1))
