"""Runs of an array-native algorithm against pymoo's own flow, step by step: the shared check
of ``tests/test_native_*.py`` (the contract kit's :func:`~algorithms.testing.check_equal_runs`,
plus: the candidate says it is native)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from algorithms.testing import check_equal_runs


def assert_same_runs(
    reference: Callable[[], Any],
    native: Callable[[], Any],
    problem: str,
    seeds: Iterable[int],
    budget: int,
) -> None:
    """Both factories' runs on ``problem`` are equal for every seed; the native one is
    recorded as ``native``, the reference is not."""
    assert getattr(native(), "implementation", None) == "native"
    # the reference must be the pymoo flow, not the native class compared with itself
    assert getattr(reference(), "implementation", "pymoo") != "native"
    check_equal_runs(reference, native, problem, list(seeds), budget)
