"""Configuration of the MOPSO (docs/spec.md §7), as validated frozen data, and the paper's
preset."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from ..core.options import check, document
from ..population import POP_SIZE


def constriction_factor(c1: float, c2: float) -> float:
    """Clerc's χ = 2 / |2 − φ − √(φ(φ − 4))| with φ = c1 + c2 (> 4); 2.05 + 2.05 → 0.72984."""
    phi = c1 + c2
    return 2.0 / abs(2.0 - phi - math.sqrt(phi * (phi - 4.0)))


@document
@dataclass(frozen=True)
class MOPSOConfig:
    """Settings of :class:`~algorithms.mopso.algorithm.MOPSO`, each declared once with its rule
    and help (:mod:`algorithms.core.options`); invalid values raise ``ValueError``."""

    pop_size: int = field(
        default=100,
        metadata=POP_SIZE | {"help": "swarm size n_P (particles evaluated per iteration)"},
    )
    archive_size: int = field(
        default=100, metadata={"help": "repository capacity n_R", "int": (1, 10_000_000)}
    )
    c1: float = field(
        default=2.05,
        metadata={
            "help": "cognitive learning factor; c1 + c2 = φ must exceed 4 for the constriction "
            "factor to exist",
            "above": 0.0,
            "remedy": "the paper uses c1 = c2 = 2.05",
        },
    )
    c2: float = field(
        default=2.05,
        metadata={
            "help": "social learning factor (see c1)",
            "above": 0.0,
            "remedy": "the paper uses c1 = c2 = 2.05",
        },
    )
    divisions: int = field(
        default=30,
        metadata={
            "help": "adaptive-grid divisions per objective (Coello et al. 2004: 30)",
            "int": (1, 1_000),
        },
    )
    grid_update: str = field(
        default="outside",
        metadata={
            "help": "'outside' recomputes the grid bounds only when a repository member falls "
            "outside them (the 2004 rule); 'always' recomputes them on every repository update",
            "choices": ("outside", "always"),
        },
    )
    mutation: bool = field(
        default=True, metadata={"help": "apply the 2004 mutation operator", "bool": True}
    )
    mutation_rate: float = field(
        default=0.5,
        metadata={
            "help": "r in the mutation probability (1 − g/G)^(5/r) (2004: 0.5)",
            "above": 0.0,
        },
    )
    leader_fitness: float = field(
        default=10.0,
        metadata={
            "help": "numerator x of the roulette fitness x / (members of the cube) (2004: 10; "
            "only ratios matter, kept for fidelity)",
            "above": 0.0,
        },
    )
    max_iterations: int | None = field(
        default=None,
        metadata={
            "help": "G of the mutation schedule; None derives it from an ('n_eval', B) "
            "termination as ⌈B / pop_size⌉ − 1 flights after the initial swarm",
            "int": (1, 10_000_000),
            "none": True,
        },
    )
    bound_velocity: str = field(
        default="keep",
        metadata={
            "help": "what happens to the velocity component of a coordinate that left its range "
            "(the coordinate itself is set to the bound): 'keep', 'zero' or 'reverse' (the 2004 "
            "paper's rule, × −1). With the constriction factor and no velocity limit, 'reverse' "
            "makes the swarm explode: the reversed velocity and the pull back from the far bound "
            "add up, so particles ping-pong between the bounds (measured: ZDT1 hypervolume 0.009 "
            "against 0.867 with 'keep')",
            "choices": ("keep", "zero", "reverse"),
        },
    )
    truncation: str = field(
        default="crowding",
        metadata={
            "help": "how a full repository is trimmed. 'crowding': from the most crowded "
            "hypercube, the member with the smallest crowding distance leaves (extremes are "
            "never removed); 'random': a uniform member of that cube (the 2004 rule read "
            "literally); 'hypervolume': the member with the smallest hypervolume contribution "
            "leaves, as in SMS-EMOA and SMPSOhv (Nebro et al., CEC 2013). In three or more "
            "objectives the 30-division grid holds one member per cube, so the grid rules exert "
            "no pressure towards the front (DTLZ2: 0.576 against 0.748 with 'hypervolume' and "
            "leaders='hypervolume')",
            "choices": ("crowding", "random", "hypervolume"),
        },
    )
    leaders: str = field(
        default="grid",
        metadata={
            "help": "'grid': roulette over occupied hypercubes with fitness 10/members (2004); "
            "'hypervolume': roulette over members with fitness = hypervolume contribution",
            "choices": ("grid", "hypervolume"),
        },
    )

    def __post_init__(self) -> None:
        check(self)
        if self.c1 + self.c2 <= 4.0:
            raise ValueError(
                f"c1 + c2 = {self.c1 + self.c2:g} must exceed 4 for the constriction factor "
                "χ = 2/|2 − φ − √(φ(φ−4))| to be real (the paper uses c1 = c2 = 2.05)"
            )

    @property
    def chi(self) -> float:
        """The constriction factor χ."""
        return constriction_factor(self.c1, self.c2)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


#: Liu et al. (2022): n_P = 1000 particles, n_R = 1500 repository, C1 = C2 = 2.05.
PAPER = MOPSOConfig(pop_size=1000, archive_size=1500, c1=2.05, c2=2.05)
#: flights of the swarm at the paper's scale: the paper gives no iteration count, 100 is our
#: choice (so a run is n_P × (1 + 100) evaluations, the first flight being the initial swarm)
PAPER_FLIGHTS = 100
