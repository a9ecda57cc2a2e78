"""Configuration of the MOPSO (docs/spec.md §7), as validated frozen data, and the paper's
preset."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any


def constriction_factor(c1: float, c2: float) -> float:
    """Clerc's χ = 2 / |2 − φ − √(φ(φ − 4))| with φ = c1 + c2 (> 4); 2.05 + 2.05 → 0.72984."""
    phi = c1 + c2
    return 2.0 / abs(2.0 - phi - math.sqrt(phi * (phi - 4.0)))


@dataclass(frozen=True)
class MOPSOConfig:
    """Settings of :class:`~algorithms.mopso.algorithm.MOPSO`.

    Attributes
    ----------
    pop_size:
        Swarm size n_P (particles evaluated per iteration).
    archive_size:
        Repository capacity n_R.
    c1, c2:
        Learning factors; their sum φ must exceed 4 for the constriction factor to exist.
    divisions:
        Adaptive-grid divisions per objective (Coello et al. 2004: 30).
    grid_update:
        ``"outside"`` recomputes the grid bounds only when a repository member falls outside
        them (the 2004 rule); ``"always"`` recomputes them on every repository update.
    mutation:
        Apply the 2004 mutation operator (on by default).
    mutation_rate:
        r in the mutation probability (1 − g/G)^(5/r) (2004: 0.5).
    leader_fitness:
        Numerator x of the roulette fitness x / (members of the cube) (2004: 10; only ratios
        matter, kept for fidelity).
    bound_velocity:
        What happens to the velocity component of a coordinate that left its range (the
        coordinate itself is set to the bound): ``"keep"`` (default), ``"zero"`` or
        ``"reverse"`` (the 2004 paper's rule, × −1). With the constriction factor and no
        velocity limit, ``"reverse"`` makes the swarm explode: the reversed velocity and the
        pull back from the far bound add up, so particles ping-pong between the bounds
        (measured: ZDT1 hypervolume 0.009 against 0.867 with ``"keep"``; see docs/deviations.md).
    truncation:
        How a full repository is trimmed. ``"crowding"`` (default): from the most crowded
        hypercube, the member with the smallest crowding distance leaves (extremes are never
        removed); ``"random"``: a uniform member of that cube (the 2004 rule read literally);
        ``"hypervolume"``: the member with the smallest hypervolume contribution leaves, as in
        SMS-EMOA and SMPSOhv (Nebro et al., CEC 2013). In three or more objectives the 30-division
        grid holds one member per cube, so the grid rules exert no pressure towards the front
        (DTLZ2: 0.576 against 0.748 with ``"hypervolume"`` and ``leaders="hypervolume"``).
    leaders:
        ``"grid"`` (default): roulette over occupied hypercubes with fitness 10/members (2004);
        ``"hypervolume"``: roulette over members with fitness = hypervolume contribution.
    max_iterations:
        G of the mutation schedule. ``None`` derives it from an ``("n_eval", B)`` termination as
        ⌈B / pop_size⌉ − 1 flights after the initial swarm.
    """

    pop_size: int = 100
    archive_size: int = 100
    c1: float = 2.05
    c2: float = 2.05
    divisions: int = 30
    grid_update: str = "outside"
    mutation: bool = True
    mutation_rate: float = 0.5
    leader_fitness: float = 10.0
    max_iterations: int | None = None
    bound_velocity: str = "keep"
    truncation: str = "crowding"
    leaders: str = "grid"

    def __post_init__(self) -> None:
        _int(self, "pop_size", 1, 10_000_000)
        _int(self, "archive_size", 1, 10_000_000)
        _int(self, "divisions", 1, 1_000)
        for name in ("c1", "c2", "mutation_rate", "leader_fitness"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
                or value <= 0
            ):
                raise ValueError(f"{name}={value!r} is not allowed; it must be a finite number > 0")
        if self.c1 + self.c2 <= 4.0:
            raise ValueError(
                f"c1 + c2 = {self.c1 + self.c2:g} must exceed 4 for the constriction factor "
                "χ = 2/|2 − φ − √(φ(φ−4))| to be real (the paper uses c1 = c2 = 2.05)"
            )
        if self.grid_update not in ("outside", "always"):
            raise ValueError(
                f"grid_update={self.grid_update!r} is not allowed; use 'outside' or 'always'"
            )
        if self.bound_velocity not in ("keep", "zero", "reverse"):
            raise ValueError(
                f"bound_velocity={self.bound_velocity!r} is not allowed; use 'keep', 'zero' or 'reverse'"
            )
        if self.truncation not in ("crowding", "random", "hypervolume"):
            raise ValueError(
                f"truncation={self.truncation!r} is not allowed; use 'crowding', 'random' or 'hypervolume'"
            )
        if self.leaders not in ("grid", "hypervolume"):
            raise ValueError(
                f"leaders={self.leaders!r} is not allowed; use 'grid' or 'hypervolume'"
            )
        if not isinstance(self.mutation, bool):
            raise ValueError(f"mutation={self.mutation!r} must be True or False")
        if self.max_iterations is not None:
            _int(self, "max_iterations", 1, 10_000_000)

    @property
    def chi(self) -> float:
        """The constriction factor χ."""
        return constriction_factor(self.c1, self.c2)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _int(obj: object, name: str, lo: int, hi: int) -> None:
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"{name}={value!r} is not allowed; it must be an integer in [{lo}, {hi}]")


#: Liu et al. (2022): n_P = 1000 particles, n_R = 1500 repository, C1 = C2 = 2.05.
PAPER = MOPSOConfig(pop_size=1000, archive_size=1500, c1=2.05, c2=2.05)
