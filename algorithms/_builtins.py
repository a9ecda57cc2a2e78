"""The built-in optimisers (registered once, when ``algorithms`` is imported).

Defaults make every entry comparable at one budget: ``pop_size`` individuals (particles,
weight vectors) are evaluated per generation in one ``evaluate`` call. Constraint handling is
stated per entry (``bench list`` shows it); every entry reports only feasible non-dominated
points in ``result().opt`` and never evaluates past an ``("n_eval", B)`` budget.
"""

from __future__ import annotations

import functools
from typing import Any

from pymoo.algorithms.moo.cmopso import CMOPSO
from pymoo.algorithms.moo.mopso_cd import MOPSO_CD
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.moo.nsga3 import NSGA3, ReferenceDirectionSurvival
from pymoo.algorithms.moo.sms import SMSEMOA
from pymoo.algorithms.moo.spea2 import SPEA2

from ._adapters import (
    BudgetedGA,
    FeasibleFront,
    LazyReferenceDirections,
    WholeIterations,
    das_dennis,
)
from ._registry import register
from .moead import ConstrainedParallelMOEAD
from .mopso import MOPSO, MOPSOConfig
from .population import check_pop_size
from .random_search import RandomSearch


def _pop(pop_size: Any) -> int:
    return check_pop_size(pop_size)


def _mopso(options: dict[str, Any]) -> MOPSO:
    """MOPSO from a factory's keyword arguments (``archive_size=None`` means ``pop_size``)."""
    opts = dict(options)
    opts["pop_size"] = _pop(opts["pop_size"])
    if opts["archive_size"] is None:
        opts["archive_size"] = opts["pop_size"]
    return MOPSO(MOPSOConfig(**opts))


_MOPSO_CONSTRAINTS = "constrained dominance; infeasible points never enter the repository"


def mopso(
    *, pop_size: int = 100, archive_size: int | None = None, c1: float = 2.05, c2: float = 2.05,
    divisions: int = 30, grid_update: str = "outside", mutation: bool = True,
    mutation_rate: float = 0.5, bound_velocity: str = "keep", truncation: str = "crowding",
    leaders: str = "grid",
) -> MOPSO:  # fmt: skip
    """``archive_size`` defaults to ``pop_size``."""
    return _mopso(locals())


class _NSGA2(FeasibleFront, BudgetedGA, NSGA2):
    pass


def nsga2(*, pop_size: int = 100) -> NSGA2:
    return _NSGA2(pop_size=_pop(pop_size))


class _NSGA3(FeasibleFront, BudgetedGA, LazyReferenceDirections, NSGA3):
    def _rebuild_ref_dirs(self, n_obj: int) -> None:
        self.ref_dirs = das_dennis(n_obj, self._ref_dir_budget)
        self.survival = ReferenceDirectionSurvival(self.ref_dirs)


def nsga3(*, pop_size: int = 100) -> NSGA3:
    size = _pop(pop_size)
    alg = _NSGA3(das_dennis(3, size), pop_size=size)
    alg._ref_dir_budget = size
    return alg


def moead(
    *, pop_size: int = 100, n_neighbors: int = 15, prob_neighbor_mating: float = 0.7
) -> ConstrainedParallelMOEAD:
    if isinstance(n_neighbors, bool) or not isinstance(n_neighbors, int) or n_neighbors < 2:
        raise ValueError(f"n_neighbors={n_neighbors!r} must be an integer >= 2")
    if not 0.0 <= float(prob_neighbor_mating) <= 1.0:
        raise ValueError(f"prob_neighbor_mating={prob_neighbor_mating!r} must lie in [0, 1]")
    return ConstrainedParallelMOEAD(_pop(pop_size), n_neighbors, float(prob_neighbor_mating))


class _SMSEMOA(FeasibleFront, BudgetedGA, SMSEMOA):
    pass


def smsemoa(*, pop_size: int = 100) -> SMSEMOA:
    return _SMSEMOA(pop_size=_pop(pop_size))


class _SPEA2(FeasibleFront, BudgetedGA, SPEA2):
    pass


def spea2(*, pop_size: int = 100) -> SPEA2:
    return _SPEA2(pop_size=_pop(pop_size))


def _agemoea_class() -> type:
    """AGE-MOEA with our mixins, built on first use: pymoo's AGE-MOEA needs numba, whose
    import is slow, so it is not imported with the package."""
    cls = globals().get("_AGEMOEA")
    if cls is None:
        from pymoo.algorithms.moo.age import AGEMOEA

        cls = type(
            "_AGEMOEA",
            (FeasibleFront, BudgetedGA, AGEMOEA),
            {"__module__": __name__, "__qualname__": "_AGEMOEA"},
        )
        globals()["_AGEMOEA"] = cls
    return cls


def __getattr__(name: str) -> Any:
    # lets pickle find the lazily built class in a process that has not built it yet
    if name == "_AGEMOEA":
        return _agemoea_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def agemoea(*, pop_size: int = 100) -> Any:
    return _agemoea_class()(pop_size=_pop(pop_size))


class _SeededTruncation:
    """Random archive truncation drawn from the run's own generator."""

    def __init__(self, algorithm: Any) -> None:
        self.algorithm = algorithm

    def __call__(self, sols: Any, k: int) -> Any:
        return self.algorithm.random_state.choice(sols, size=k, replace=False)


class _MOPSOCD(FeasibleFront, WholeIterations, MOPSO_CD):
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


def mopso_cd(*, pop_size: int = 100, archive_size: int | None = None) -> MOPSO_CD:
    size = _pop(pop_size)
    return _MOPSOCD(
        pop_size=size, archive_size=size if archive_size is None else _pop(archive_size)
    )


class _SeededSurvivalTruncation:
    """Archive truncation by a survival operator that draws from the run's own generator."""

    def __init__(self, algorithm: Any, survival: Any) -> None:
        self.algorithm = algorithm
        self.survival = survival

    def __call__(self, sols: Any, k: int) -> Any:
        alg = self.algorithm
        return self.survival.do(alg.problem, sols, n_survive=k, random_state=alg.random_state)


class _CMOPSO(FeasibleFront, WholeIterations, CMOPSO):
    """pymoo 0.6.2's CMOPSO truncates its elite archive with a tournament survival that gets
    no random state, so it draws from an unseeded generator: the same seed gave different
    runs. The truncation here draws from the run's ``random_state``."""

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        super()._setup(problem, **kwargs)
        self.elites.truncation = _SeededSurvivalTruncation(self, self.elites.truncation.survival)


def cmopso(*, pop_size: int = 100) -> CMOPSO:
    return _CMOPSO(pop_size=_pop(pop_size))


def random_search(*, pop_size: int = 100) -> RandomSearch:
    return RandomSearch(pop_size=_pop(pop_size))


def register_builtins() -> None:
    """Register the built-in optimisers (called once, when the package is imported)."""
    register(
        "mopso",
        mopso,
        description="the paper's MOPSO (docs/spec.md §7): constriction, adaptive-grid repository, roulette leaders",
        constraints=_MOPSO_CONSTRAINTS,
    )
    register(
        "mopso-hv",
        functools.partial(mopso, truncation="hypervolume", leaders="hypervolume"),
        description="our MOPSO with hypervolume-contribution repository truncation and leader roulette (SMPSOhv-like)",
        constraints=_MOPSO_CONSTRAINTS,
    )
    register(
        "mopso-paper",
        functools.partial(mopso, pop_size=1000, archive_size=1500),
        description="our MOPSO at the paper's scale: n_P = 1000 particles, n_R = 1500 repository",
        constraints=_MOPSO_CONSTRAINTS,
        tags=("paper-scale",),
    )
    register(
        "nsga2",
        nsga2,
        description="NSGA-II (pymoo defaults: SBX η=15, PM η=20)",
        constraints="constrained domination in survival and tournaments",
    )
    register(
        "nsga3",
        nsga3,
        description="NSGA-III with the largest Das–Dennis lattice of at most pop_size directions",
        constraints="constrained domination (feasible first) in survival",
    )
    register(
        "moead",
        moead,
        description="batched MOEA/D (one offspring per weight, one evaluate call per generation), 15 neighbours, p_nb = 0.7",
        constraints="Deb's feasibility rules in the neighbour replacement (our addition)",
    )
    register(
        "smsemoa",
        smsemoa,
        description="SMS-EMOA, generational: pop_size offspring per generation",
        constraints="constrained domination in survival",
    )
    register(
        "spea2",
        spea2,
        description="SPEA2 (archive = population)",
        constraints="infeasible solutions filtered first in survival",
    )
    register(
        "agemoea",
        agemoea,
        description="AGE-MOEA (adaptive geometry estimation)",
        constraints="constrained domination in survival",
    )
    register(
        "mopso-cd",
        mopso_cd,
        description="pymoo's MOPSO with a crowding-distance archive",
        constraints="none during search (Pareto dominance on F only); the reported front is filtered to feasible points",
    )
    register(
        "cmopso",
        cmopso,
        description="pymoo's competitive-mechanism MOPSO (Zhang et al. 2018)",
        constraints="SPEA2 survival with infeasible solutions filtered first",
    )
    register(
        "random",
        random_search,
        description="uniform random search in the bounds (the floor)",
        constraints="feasible non-dominated archive of all samples",
    )
