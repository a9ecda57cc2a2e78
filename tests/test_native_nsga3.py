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
# OSY's seeds 3, 6, 7 and 9 tie two distinct infeasible members' violations in a tournament,
# which pymoo draws from an unseeded generator (its own runs then differ): left out here,
# run below with the ties seeded on both sides.
CASES = [
    ("zdt1", 3050, (0, 1, 7)),
    ("dtlz2", 2040, (0, 1, 7)),
    ("bnh", 2010, (0, 1, 7)),
    ("tnk", 2000, (0, 1, 7)),
    ("osy", 2030, (0, 1, 2)),
]


@pytest.mark.parametrize(("problem", "budget", "seeds"), CASES)
def test_native_nsga3_equals_pymoo(problem: str, budget: int, seeds: tuple[int, ...]) -> None:
    assert_same_runs(lambda: _peers.NSGA3(60), lambda: NSGA3(pop_size=60), problem, seeds, budget)


def _seeded_comparison(pop: Any, P: np.ndarray, random_state: Any = None, **_: Any) -> Any:
    """pymoo's ``comp_by_cv_then_random`` with every tie drawn from the run's generator."""
    winners = np.empty(len(P), dtype=int)
    for i, (a, b) in enumerate(P):
        cv_a, cv_b = pop[a].CV[0], pop[b].CV[0]
        if (cv_a > 0.0 or cv_b > 0.0) and cv_a != cv_b:
            winners[i] = a if cv_a < cv_b else b
        else:
            winners[i] = random_state.choice([a, b])
    return winners[:, None]


def _seeded_reference() -> Any:
    algorithm = _peers.NSGA3(60)
    algorithm.mating.selection = TournamentSelection(func_comp=_seeded_comparison)
    return algorithm


def test_seeded_ties_equal_pymoo_with_seeded_ties() -> None:
    assert_same_runs(
        _seeded_reference,
        lambda: NSGA3(pop_size=60, seeded_ties=True),
        "osy",
        seeds=(3, 6, 7, 9),
        budget=2030,
    )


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
