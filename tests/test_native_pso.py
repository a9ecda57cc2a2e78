"""The array-native PSOs reproduce the reference MOPSO-CD and CMOPSO run for run."""

from __future__ import annotations

import pytest

from algorithms import _builtins
from algorithms.native.mopso_cd import MOPSOCD

from .native_runs import assert_same_runs

# two and three objectives, three constrained problems; budgets that stop before an
# iteration that would overrun (the swarm moves as a whole)
CASES = [("zdt1", 3050), ("dtlz2", 2040), ("bnh", 2010), ("tnk", 2000), ("osy", 2030)]


@pytest.mark.parametrize(("problem", "budget"), CASES)
def test_native_mopso_cd_equals_reference(problem: str, budget: int) -> None:
    assert_same_runs(
        lambda: _builtins.mopso_cd(pop_size=60),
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
            lambda: _builtins.mopso_cd(pop_size=60, archive_size=archive_size),
            lambda: MOPSOCD(pop_size=60, archive_size=archive_size),
            problem,
            seeds=(2, 3),
            budget=3000,
        )
