"""The array-native PSOs reproduce the reference MOPSO-CD and CMOPSO run for run."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.moo.cmopso import angle_between
from pymoo.core.duplicate import DefaultDuplicateElimination
from pymoo.core.population import Population

import algorithms
from algorithms.native import mopso_cd
from algorithms.native.cmopso import CMOPSO, winners_by_angle
from algorithms.native.mopso_cd import (
    MOPSOCD,
    _tournaments_in_turn,
    crowding_tournaments,
    repeats,
)

from .native_runs import assert_same_runs

# two and three objectives, three constrained problems; budgets that stop before an
# iteration that would overrun (the swarm moves as a whole)
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_mopso_cd_equals_reference(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: algorithms.create_reference("mopso-cd", pop_size=60),
        lambda: MOPSOCD(pop_size=60, archive_size=60),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


@pytest.mark.parametrize("archive_size", [20, 150])
def test_native_mopso_cd_other_archive_sizes(archive_size: int) -> None:
    # a small archive is cut every iteration; above 100 ``Archive.add`` cuts to 100
    for problem in ("dtlz2", "bnh"):
        assert_same_runs(
            lambda: algorithms.create_reference("mopso-cd", pop_size=60, archive_size=archive_size),
            lambda: MOPSOCD(pop_size=60, archive_size=archive_size),
            problem,
            seeds=(2, 3),
            budget=3000,
        )


@pytest.mark.parametrize("n", [2, 3, 4, 5, 30, 201])
def test_crowding_tournaments_draw_as_pymoo(n: int) -> None:
    # numpy's choice(remaining, 3, replace=False) one tournament at a time is the reference
    for seed in range(20):
        crowding = np.random.default_rng(seed).random(n)
        crowding[::7] = np.inf  # boundary points: ties among the highest
        crowding[1::5] = crowding[0]  # ties below
        for k in {1, n // 2, n - 1, n}:
            fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
            slow.random()
            fast.random()  # a pending half word: the raw words must follow it
            got = crowding_tournaments(crowding, k, fast)
            want = _tournaments_in_turn(crowding, list(range(n)), k, slow)
            assert got == want
            assert fast.bit_generator.state == slow.bit_generator.state


def test_crowding_tournaments_rewind_on_rejection(monkeypatch: pytest.MonkeyPatch) -> None:
    # a word Lemire would reject sends the draws back to pymoo's loop from the same state
    monkeypatch.setattr(mopso_cd, "_LOW", np.uint64(0))
    crowding = np.random.default_rng(3).random(50)
    fast, slow = np.random.default_rng(4), np.random.default_rng(4)
    assert crowding_tournaments(crowding, 20, fast) == _tournaments_in_turn(
        crowding, list(range(50)), 20, slow
    )
    assert fast.bit_generator.state == slow.bit_generator.state


def test_repeats_equal_pymoo_elimination() -> None:
    rng = np.random.default_rng(0)
    x = rng.random((80, 4))
    x[10:20] = x[:10]
    x[30, 0] = np.nan
    x[40] = x[41] + 1e-40
    x[50:60, :] = 0.0
    x[55, 2] = 1e-300
    eliminator = DefaultDuplicateElimination(epsilon=1e-32)
    want = eliminator.do(Population.new(X=x)).get("X")
    assert np.array_equal(x[~repeats(x, 1e-32)], want, equal_nan=True)


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_cmopso_equals_reference(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: algorithms.create_reference("cmopso", pop_size=60),
        lambda: CMOPSO(pop_size=60),
        problem,
        seeds=(0, 1, 7),
        budget=budget,
    )


def test_winners_by_angle_equal_pymoo() -> None:
    rng = np.random.default_rng(1)
    elites, x = rng.random((15, 12)) - 0.3, rng.random((200, 12)) - 0.5
    idx = rng.integers(0, 15, size=(200, 2))
    want = [min(a, b, key=lambda e: angle_between(elites[e], x[i])) for i, (a, b) in enumerate(idx)]
    assert np.array_equal(winners_by_angle(elites, x, idx), want)
