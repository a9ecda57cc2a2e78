"""The built-in optimisers (registered once, when ``algorithms`` is imported).

Defaults make every entry comparable at one budget: ``pop_size`` individuals (particles,
weight vectors) are evaluated per generation in one ``evaluate`` call. Constraint handling is
stated per entry (``bench list`` shows it); every entry reports only feasible non-dominated
points in ``result().opt`` and never evaluates past an ``("n_eval", B)`` budget.

Registering reads only the factories' signatures (their options and defaults), so this module
imports no optimiser: each factory validates its arguments, then imports its class (pymoo's
peers from :mod:`._peers`, our MOPSO, MOEA/D and random search from their modules).
"""

from __future__ import annotations

import functools
import importlib
from typing import TYPE_CHECKING, Any

from ._registry import REGISTRY, register
from .core.options import check_int
from .core.registry import WARM_UP
from .mopso.config import PAPER, MOPSOConfig
from .population import check_pop_size
from .smpso.config import SMPSOConfig

if TYPE_CHECKING:
    from pymoo.core.algorithm import Algorithm

    from .mopso.algorithm import MOPSO
    from .smpso.algorithm import SMPSO


def _pop(pop_size: Any) -> int:
    return check_pop_size(pop_size)


def _class(path: str, *, pop_size: int = 100) -> Algorithm:
    """``Class(pop_size=...)`` of ``path`` (``module:Class`` in this package), imported when
    called: the factory of every entry whose only option is the population, and of its
    reference (the same function with the pymoo flow's path)."""
    size = _pop(pop_size)
    module, name = path.split(":")
    cls = getattr(importlib.import_module(f"{__package__}.{module}"), name)
    return cls(pop_size=size)


def _entry(native: str, reference: str) -> dict[str, Any]:
    """The factory and reference of an entry built by :func:`_class`."""
    return {
        "factory": functools.partial(_class, native),
        "reference": functools.partial(_class, reference),
    }


def _mopso(options: dict[str, Any]) -> MOPSO:
    """MOPSO from a factory's keyword arguments (``archive_size=None`` means ``pop_size``)."""
    opts = dict(options)
    opts["pop_size"] = _pop(opts["pop_size"])
    if opts["archive_size"] is None:
        opts["archive_size"] = opts["pop_size"]
    config = MOPSOConfig(**opts)
    from .mopso.algorithm import MOPSO

    return MOPSO(config)


_MOPSO_CONSTRAINTS = "constrained dominance; infeasible points never enter the repository"


def mopso(
    *, pop_size: int = 100, archive_size: int | None = None, c1: float = 2.05, c2: float = 2.05,
    divisions: int = 30, grid_update: str = "outside", mutation: bool = True,
    mutation_rate: float = 0.5, bound_velocity: str = "keep", truncation: str = "crowding",
    leaders: str = "grid",
) -> MOPSO:  # fmt: skip
    """``archive_size`` defaults to ``pop_size``."""
    return _mopso(locals())


def smpso(
    *, pop_size: int = 100, archive_size: int = 100, c1_min: float = 1.5, c1_max: float = 2.5,
    c2_min: float = 1.5, c2_max: float = 2.5, inertia: float = 0.1, mutation_eta: float = 20.0,
    mutation_every: int = 6, pbest: str = "replace",
) -> SMPSO:  # fmt: skip
    """SMPSO (Nebro et al. 2009) with jMetalPy's defaults; options as :class:`SMPSOConfig`."""
    opts = dict(locals())
    opts["pop_size"] = _pop(opts["pop_size"])
    config = SMPSOConfig(**opts)
    from .smpso.algorithm import SMPSO

    return SMPSO(config)


def _nsga3(native: bool, *, pop_size: int) -> Algorithm:
    size = _pop(pop_size)
    if native:
        from .native.nsga3 import NSGA3

        return NSGA3(pop_size=size, seeded_ties=True)
    from . import _peers

    return _peers.NSGA3(size)


def nsga3(*, pop_size: int = 100) -> Algorithm:
    return _nsga3(True, pop_size=pop_size)


def _moead(
    native: bool, *, pop_size: int, n_neighbors: int, prob_neighbor_mating: float
) -> Algorithm:
    n_neighbors = check_int("n_neighbors", n_neighbors, 2)
    if not 0.0 <= float(prob_neighbor_mating) <= 1.0:
        raise ValueError(f"prob_neighbor_mating={prob_neighbor_mating!r} must lie in [0, 1]")
    size, p_nb = _pop(pop_size), float(prob_neighbor_mating)
    if native:
        from .native.moead import MOEAD

        return MOEAD(size, n_neighbors, p_nb)
    from .moead import ConstrainedParallelMOEAD

    return ConstrainedParallelMOEAD(size, n_neighbors, p_nb)


def moead(
    *, pop_size: int = 100, n_neighbors: int = 15, prob_neighbor_mating: float = 0.7
) -> Algorithm:
    return _moead(
        True, pop_size=pop_size, n_neighbors=n_neighbors, prob_neighbor_mating=prob_neighbor_mating
    )


def _mopso_cd(native: bool, *, pop_size: int, archive_size: int | None) -> Algorithm:
    size = _pop(pop_size)
    archive = size if archive_size is None else _pop(archive_size)
    if native:
        from .native.mopso_cd import MOPSOCD

        return MOPSOCD(pop_size=size, archive_size=archive)
    from . import _peers

    return _peers.MOPSOCD(pop_size=size, archive_size=archive)


def mopso_cd(*, pop_size: int = 100, archive_size: int | None = None) -> Algorithm:
    return _mopso_cd(True, pop_size=pop_size, archive_size=archive_size)


#: the families of optimisers, each a registry tag: what a study groups by (an optimiser
#: from another library has the tag ``outside`` instead, a derivative-based one ``gradient``)
FAMILIES = ("generational", "decomposition", "swarm", "random-search", "outside", "gradient")
#: the family of each built-in optimiser of this module
_FAMILY = {
    "mopso": "swarm", "mopso-hv": "swarm", "mopso-paper": "swarm", "smpso": "swarm",
    "mopso-cd": "swarm", "cmopso": "swarm", "nsga2": "generational", "nsga3": "generational",
    "smsemoa": "generational", "spea2": "generational", "agemoea": "generational",
    "moead": "decomposition", "random": "random-search",
}  # fmt: skip


def _register(name: str, factory: Any, *, tags: tuple[str, ...] = (), **facts: Any) -> None:
    """``register`` with the entry's family among its tags."""
    register(name, factory, tags=(*tags, _FAMILY[name]), **facts)


def register_builtins() -> None:
    """Register the built-in optimisers (called once, when the package is imported)."""
    _register(
        "mopso",
        mopso,
        description="the paper's MOPSO (docs/spec.md §7): constriction, adaptive-grid repository, roulette leaders",
        constraints=_MOPSO_CONSTRAINTS,
    )
    _register(
        "mopso-hv",
        functools.partial(mopso, truncation="hypervolume", leaders="hypervolume"),
        description="our MOPSO with hypervolume-contribution repository truncation and leader roulette (SMPSOhv-like)",
        constraints=_MOPSO_CONSTRAINTS,
    )
    _register(
        "mopso-paper",
        functools.partial(mopso, pop_size=PAPER.pop_size, archive_size=PAPER.archive_size),
        description=f"our MOPSO at the paper's scale: n_P = {PAPER.pop_size} particles, "
        f"n_R = {PAPER.archive_size} repository",
        constraints=_MOPSO_CONSTRAINTS,
        tags=("paper-scale",),
    )
    _register(
        "smpso",
        smpso,
        description="SMPSO (Nebro et al. 2009): constricted velocities (c1, c2 ~ U[1.5, 2.5], w = 0.1) "
        "clamped to half the range, polynomial mutation on every 6th particle, crowding-distance "
        "leader archive (100) with binary-tournament leaders",
        constraints="constrained dominance for personal bests and the leader archive",
    )
    _register(
        "nsga2",
        **_entry("native.nsga2:NSGA2", "_peers:NSGA2"),
        description="NSGA-II (pymoo defaults: SBX η=15, PM η=20), on arrays",
        constraints="constrained domination in survival and tournaments",
    )
    _register(
        "nsga3",
        nsga3,
        description="NSGA-III with the largest Das–Dennis lattice of at most pop_size directions, on arrays",
        constraints="constrained domination (feasible first) in survival",
        reference=functools.partial(_nsga3, False),
    )
    _register(
        "moead",
        moead,
        description="batched MOEA/D (one offspring per weight, one evaluate call per generation), 15 neighbours, p_nb = 0.7",
        constraints="Deb's feasibility rules in the neighbour replacement (our addition)",
        reference=functools.partial(_moead, False),
    )
    _register(
        "smsemoa",
        **_entry("native.smsemoa:SMSEMOA", "_peers:SMSEMOA"),
        description="SMS-EMOA, generational: pop_size offspring per generation, on arrays",
        constraints="constrained domination in survival",
    )
    _register(
        "spea2",
        **_entry("native.spea2:SPEA2", "_peers:SPEA2"),
        description="SPEA2 (archive = population), on arrays",
        constraints="infeasible solutions filtered first in survival",
    )
    _register(
        "agemoea",
        **_entry("native.agemoea:AGEMOEA", "_peers:AGEMOEA"),
        description="AGE-MOEA (adaptive geometry estimation), on arrays",
        constraints="constrained domination in survival",
        tags=(WARM_UP,),  # pymoo's numba kernels compile on the first survival
    )
    _register(
        "mopso-cd",
        mopso_cd,
        description="pymoo's MOPSO with a crowding-distance archive, on arrays",
        constraints="none during search (Pareto dominance on F only); the reported front is filtered to feasible points",
        reference=functools.partial(_mopso_cd, False),
    )
    _register(
        "cmopso",
        **_entry("native.cmopso:CMOPSO", "_peers:CMOPSO"),
        description="pymoo's competitive-mechanism MOPSO (Zhang et al. 2018), on arrays",
        constraints="SPEA2 survival with infeasible solutions filtered first",
    )
    _register(
        "random",
        **_entry("native.random_search:RandomSearch", "random_search:RandomSearch"),
        description="uniform random search in the bounds (the floor)",
        constraints="feasible non-dominated archive of all samples",
    )
    importlib.import_module(f"{__package__}.asktell.entries").register_entries()  # outside libs
    importlib.import_module(f"{__package__}.gradient.entries").register_entries()  # ipopt-ms


REGISTRY.register_later(register_builtins)
