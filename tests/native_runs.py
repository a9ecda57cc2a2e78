"""Runs of an array-native algorithm against pymoo's own flow, step by step: the shared check
of ``tests/test_native_*.py``.

Two runs are the same when every ``evaluate`` call receives the same positions (bit for bit,
in the same order), the final populations and reported fronts are equal and both generators
end in the same state (no draw more, none fewer).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from algorithms.testing import _Recording as Recording


def run(algorithm: Any, problem: str, seed: int, budget: int) -> tuple[Recording, Any]:
    """``algorithm``'s run on ``problem``; the recording keeps every batch (``.x``)."""
    recording = Recording(get_problem(problem))
    res = minimize(recording, algorithm, ("n_eval", budget), seed=seed)
    return recording, res


def _values(pop: Any, key: str) -> np.ndarray | None:
    return None if pop is None or len(pop) == 0 else np.asarray(pop.get(key), dtype=float)


def assert_same_runs(
    reference: Callable[[], Any],
    native: Callable[[], Any],
    problem: str,
    seeds: Iterable[int],
    budget: int,
) -> None:
    """Run both factories' algorithms on ``problem`` for each seed; fail at the first
    difference, naming the seed and the batch."""
    for seed in seeds:
        ref, ref_res = run(reference(), problem, seed, budget)
        new, new_res = run(native(), problem, seed, budget)
        where = f"{problem}, seed {seed}"
        assert new_res.algorithm.implementation == "native", where
        assert len(new.x) == len(ref.x), f"{where}: {len(new.x)} batches, pymoo made {len(ref.x)}"
        for i, (a, b) in enumerate(zip(ref.x, new.x, strict=True)):
            assert a.shape == b.shape and np.array_equal(a, b), f"{where}: batch {i} differs"
        for key in ("X", "F"):
            want, got = _values(ref_res.algorithm.pop, key), _values(new_res.algorithm.pop, key)
            assert (want is None and got is None) or np.array_equal(want, got), (
                f"{where}: final population {key}"
            )
            want, got = _values(ref_res.opt, key), _values(new_res.opt, key)
            assert (want is None and got is None) or np.array_equal(want, got), (
                f"{where}: reported front {key}"
            )
        assert (
            new_res.algorithm.random_state.bit_generator.state
            == ref_res.algorithm.random_state.bit_generator.state
        ), f"{where}: the generators end in different states"
