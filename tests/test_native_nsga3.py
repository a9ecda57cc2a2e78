"""The array-native NSGA-III reproduces pymoo's NSGA-III run for run."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from pymoo.operators.selection.tournament import TournamentSelection

from algorithms import _peers
from algorithms.native.nsga3 import NSGA3, cv_then_random
from algorithms.native.pop import Pop

from .native_runs import assert_same_runs

# two and three objectives, three constrained problems; budgets that end in a cut generation.
# OSY's seeds 3, 6, 7 and 9 tie two distinct infeasible members' violations in a tournament:
# our reference draws that coin from the run's generator (stock pymoo from an unseeded one).
CASES = [
    ("zdt1", 3050, (0, 1, 7)),
    ("dtlz2", 2040, (0, 1, 7)),
    ("bnh", 2010, (0, 1, 7)),
    ("tnk", 2000, (0, 1, 7)),
    ("osy", 2030, (0, 1, 2, 3, 6, 7, 9)),
]


@pytest.mark.parametrize(("problem", "budget", "seeds"), CASES)
def test_native_nsga3_equals_pymoo(problem: str, budget: int, seeds: tuple[int, ...]) -> None:
    assert_same_runs(
        lambda: _peers.NSGA3(60),
        lambda: NSGA3(pop_size=60, seeded_ties=True),
        problem,
        seeds,
        budget,
    )


def _stock_pymoo() -> Any:
    """pymoo's own tournament, whose coin between equal violations is unseeded."""
    from pymoo.algorithms.moo.nsga3 import comp_by_cv_then_random

    algorithm = _peers.NSGA3(60)
    algorithm.mating.selection = TournamentSelection(func_comp=comp_by_cv_then_random)
    return algorithm


def test_unseeded_ties_follow_stock_pymoo_where_it_is_reproducible() -> None:
    assert_same_runs(_stock_pymoo, lambda: NSGA3(pop_size=60), "osy", seeds=(0, 1, 2), budget=2030)


def test_tournament_draws_as_one_choice_per_pair() -> None:
    """The vectorised draw equals pymoo's ``rng.choice([a, b])`` per pair, whatever the
    generator's buffered half-word, and leaves the generator in the same state."""
    cv = np.array([0.0, 0.0, 1.0, 1.0, 2.0, 0.0])
    pop = Pop(np.zeros((6, 1)), np.zeros((6, 2)), np.zeros((6, 0)), cv)
    pairs = np.random.default_rng(5).integers(0, 6, size=(41, 2))
    for offset in (0, 1):
        mine, theirs = np.random.default_rng(3), np.random.default_rng(3)
        for rng in (mine, theirs):
            rng.integers(0, 2, size=offset)  # leaves a half-word buffered when odd
        got = cv_then_random(pop, pairs, mine, None)
        want = []
        for a, b in pairs:
            if (cv[a] > 0 or cv[b] > 0) and cv[a] != cv[b]:
                want.append(a if cv[a] < cv[b] else b)
            else:
                want.append(theirs.choice([a, b]))
        assert np.array_equal(got, want)
        assert mine.bit_generator.state == theirs.bit_generator.state
