"""pymoo's optimisers under our contract (:mod:`._adapters`' mixins), one class per built-in
entry that needs one.

The factories of :mod:`._builtins` import this module when they build an algorithm, so
registering (and listing) the optimisers never imports pymoo's algorithms. The classes are
module-level, so an algorithm pickles and a fresh process finds its class by name.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.algorithms.moo import cmopso, mopso_cd, nsga2, nsga3, sms, spea2
from pymoo.operators.selection.tournament import TournamentSelection

from ._adapters import (
    BudgetedGA,
    FeasibleFront,
    LazyReferenceDirections,
    WholeIterations,
    das_dennis,
)


class NSGA2(FeasibleFront, BudgetedGA, nsga2.NSGA2):
    pass


def cv_then_seeded_random(pop: Any, P: np.ndarray, random_state: Any = None, **_: Any) -> Any:
    """pymoo 0.6.2's NSGA-III tournament (``comp_by_cv_then_random``: the smaller violation
    wins, else a coin) with every coin drawn from the run's generator, in pair order. pymoo's
    own draws the coin between two equally infeasible members from a fresh, unseeded
    generator, so the same seed gave different runs (4 of 12 seeds on OSY)."""
    winners = np.empty(len(P), dtype=int)
    for i, (a, b) in enumerate(P):
        cv_a, cv_b = pop[a].CV[0], pop[b].CV[0]
        if (cv_a > 0.0 or cv_b > 0.0) and cv_a != cv_b:
            winners[i] = a if cv_a < cv_b else b
        else:
            winners[i] = random_state.choice([a, b])
    return winners[:, None]


class NSGA3(FeasibleFront, BudgetedGA, LazyReferenceDirections, nsga3.NSGA3):
    """NSGA-III whose reference directions follow the problem's number of objectives: the
    largest Das–Dennis lattice of at most ``pop_size`` (the budget given at construction),
    and whose tournament coins are seeded (:func:`cv_then_seeded_random`)."""

    def __init__(self, pop_size: int) -> None:
        super().__init__(
            das_dennis(3, pop_size),
            pop_size=pop_size,
            selection=TournamentSelection(func_comp=cv_then_seeded_random),
        )
        self._ref_dir_budget = pop_size

    def _rebuild_ref_dirs(self, n_obj: int) -> None:
        self.ref_dirs = das_dennis(n_obj, self._ref_dir_budget)
        self.survival = nsga3.ReferenceDirectionSurvival(self.ref_dirs)


class SMSEMOA(FeasibleFront, BudgetedGA, sms.SMSEMOA):
    pass


class SPEA2(FeasibleFront, BudgetedGA, spea2.SPEA2):
    pass


def agemoea_class() -> type:
    """AGE-MOEA with our mixins, built on first use: pymoo's AGE-MOEA needs numba, whose
    import is slow, so it is not imported with this module."""
    cls = globals().get("AGEMOEA")
    if cls is None:
        from pymoo.algorithms.moo.age import AGEMOEA

        cls = type(
            "AGEMOEA",
            (FeasibleFront, BudgetedGA, AGEMOEA),
            {"__module__": __name__, "__qualname__": "AGEMOEA"},
        )
        globals()["AGEMOEA"] = cls
    return cls


def __getattr__(name: str) -> Any:
    # lets pickle find the lazily built class in a process that has not built it yet
    if name == "AGEMOEA":
        return agemoea_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _SeededTruncation:
    """Random archive truncation drawn from the run's own generator."""

    def __init__(self, algorithm: Any) -> None:
        self.algorithm = algorithm

    def __call__(self, sols: Any, k: int) -> Any:
        return self.algorithm.random_state.choice(sols, size=k, replace=False)


class MOPSOCD(FeasibleFront, WholeIterations, mopso_cd.MOPSO_CD):
    """pymoo 0.6.2's MOPSO_CD keeps its crowding archive in ``self.archive``, which pymoo's
    ``Algorithm.advance`` also feeds (``Archive.add``) and, once it overflows, truncates with
    an unseeded generator: the same seed gave different runs. The truncation here draws from
    the run's ``random_state`` instead."""

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        super()._setup(problem, **kwargs)
        self.archive: Any = self._seeded(self.archive)

    def _update_archive(self, pop: Any) -> Any:
        return self._seeded(super()._update_archive(pop))

    def _seeded(self, archive: Any) -> Any:
        archive.truncation = _SeededTruncation(self)
        return archive


class _SeededSurvivalTruncation:
    """Archive truncation by a survival operator that draws from the run's own generator."""

    def __init__(self, algorithm: Any, survival: Any) -> None:
        self.algorithm = algorithm
        self.survival = survival

    def __call__(self, sols: Any, k: int) -> Any:
        alg = self.algorithm
        return self.survival.do(alg.problem, sols, n_survive=k, random_state=alg.random_state)


class CMOPSO(FeasibleFront, WholeIterations, cmopso.CMOPSO):
    """pymoo 0.6.2's CMOPSO truncates its elite archive with a tournament survival that gets
    no random state, so it draws from an unseeded generator: the same seed gave different
    runs. The truncation here draws from the run's ``random_state``."""

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        super()._setup(problem, **kwargs)
        self.elites.truncation = _SeededSurvivalTruncation(self, self.elites.truncation.survival)
