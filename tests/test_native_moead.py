"""The array-native MOEA/D reproduces the reference ``ConstrainedParallelMOEAD`` run for run."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.problems import get_problem

import algorithms
from algorithms.native.moead import MOEAD
from algorithms.native.pop import Pop

from .native_runs import assert_same_runs

# two and three objectives (Tchebycheff, PBI), three constrained problems; budgets that end
# in a cut generation
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_moead_equals_reference(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: algorithms.create_reference(
            "moead", pop_size=60, n_neighbors=10, prob_neighbor_mating=0.7
        ),
        lambda: MOEAD(pop_size=60, n_neighbors=10, prob_neighbor_mating=0.7),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


def test_native_moead_defaults_equal_reference() -> None:
    assert_same_runs(
        lambda: algorithms.create_reference("moead"),
        lambda: MOEAD(),
        "dtlz2",
        seeds=(3,),
        budget=1500,
    )


def test_pbi_equals_pymoo_bit_for_bit() -> None:
    from pymoo.decomposition.pbi import PBI

    from algorithms.native.moead import pbi

    rng = np.random.default_rng(11)
    dec = PBI()
    for n_obj in (2, 3, 4, 5):
        f = rng.random((3000, n_obj)) * 10.0 ** rng.uniform(-3, 3, size=n_obj) - 0.5
        w = rng.random((3000, n_obj))
        w[rng.random(w.shape) < 0.3] = 0.0  # lattice weights have zeros
        w[w.sum(axis=1) == 0, 0] = 1.0
        ideal = f.min(axis=0) - rng.random(n_obj)
        want = dec.do(f, weights=w, _type="one_to_one", ideal_point=ideal)
        assert np.array_equal(pbi(f, w, ideal - dec.eps, dec.theta), want)


@pytest.mark.parametrize("n_obj", [2, 3])
def test_all_slots_at_once_equal_one_offspring_after_the_other(n_obj: int) -> None:
    # coarse values give ties in CV and in decomposed value; a third of the points infeasible
    rng = np.random.default_rng(n_obj)
    problem = get_problem("zdt1" if n_obj == 2 else "dtlz2")
    for _ in range(30):
        alg = MOEAD(pop_size=40, n_neighbors=8)
        alg.setup(problem, termination=("n_eval", 100), seed=0)
        n_pop = alg.pop_size
        n_off = int(rng.integers(1, n_pop + 1))

        def pop(n: int) -> Pop:
            f = np.round(rng.random((n, n_obj)), 1)
            cv = np.where(rng.random(n) < 0.3, np.round(rng.random(n), 1), 0.0)
            return Pop(rng.random((n, 2)), f, cv[:, None], cv)

        parents, children = pop(n_pop), pop(n_off)
        alg.ideal = np.minimum(parents.F.min(axis=0), children.F.min(axis=0))
        indices = rng.permutation(n_pop)[:n_off]
        want = alg._winners_in_turn(parents, children, indices)
        got = alg._winners(parents, children, indices)
        assert got is not None and np.array_equal(got, want)
        children.CV[0] = np.nan  # no total order left: the caller takes the sequential rule
        assert alg._winners(parents, children, indices) is None


@pytest.mark.parametrize("n", [2, 3, 15, 91])
def test_neighbour_pair_draws_as_choice(n: int) -> None:
    from algorithms.native.moead import _neighbour_pair

    for seed in range(50):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        for k in range(10):
            if k % 3 == 0:  # a double between pairs leaves half a 64-bit word buffered
                a.random(), b.random()
            assert tuple(int(v) for v in a.choice(n, 2, replace=False)) == _neighbour_pair(b, n)
            assert a.bit_generator.state == b.bit_generator.state
