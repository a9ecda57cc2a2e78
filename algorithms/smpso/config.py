"""Configuration of SMPSO (Nebro et al. 2009) as validated frozen data (plain Python: reading
the registry's options imports no NumPy; the formulas are in :mod:`.velocity`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from ..core.options import check, document
from ..population import POP_SIZE


@document
@dataclass(frozen=True)
class SMPSOConfig:
    """Settings of :class:`~algorithms.smpso.algorithm.SMPSO` (defaults: Nebro et al. 2009 and
    jMetalPy 1.10's ``SMPSO``); invalid values raise ``ValueError`` naming the value and the
    allowed range."""

    pop_size: int = field(
        default=100, metadata=POP_SIZE | {"help": "swarm size (particles evaluated per iteration)"}
    )
    archive_size: int = field(
        default=100,
        metadata={
            "help": "capacity of the crowding-distance leader archive",
            "int": (1, 10_000_000),
        },
    )
    c1_min: float = field(
        default=1.5,
        metadata={
            "help": "lower end of the cognitive factor c1 ~ U[c1_min, c1_max]",
            "number": (0.0, 10.0),
        },
    )
    c1_max: float = field(
        default=2.5,
        metadata={"help": "upper end of c1 ~ U[c1_min, c1_max]", "number": (0.0, 10.0)},
    )
    c2_min: float = field(
        default=1.5,
        metadata={
            "help": "lower end of the social factor c2 ~ U[c2_min, c2_max]",
            "number": (0.0, 10.0),
        },
    )
    c2_max: float = field(
        default=2.5,
        metadata={"help": "upper end of c2 ~ U[c2_min, c2_max]", "number": (0.0, 10.0)},
    )
    inertia: float = field(
        default=0.1,
        metadata={"help": "inertia weight w on the previous velocity", "number": (0.0, 1.0)},
    )
    mutation_eta: float = field(
        default=20.0,
        metadata={
            "help": "distribution index of the polynomial mutation (probability 1/n_var per variable)",
            "number": (0.0, 1000.0),
            "above": 0.0,
        },
    )
    mutation_every: int = field(
        default=6,
        metadata={
            "help": "the particles whose index is a multiple of this are mutated (jMetal: 6)",
            "int": (1, 10_000_000),
        },
    )
    pbest: str = field(
        default="replace",
        metadata={
            "help": "personal-best rule under constrained dominance: 'replace' (jMetal): the new "
            "position replaces the best unless the best dominates it; 'coin': the new position "
            "replaces it if it dominates, and with probability 1/2 if neither dominates",
            "choices": ("replace", "coin"),
        },
    )

    def __post_init__(self) -> None:
        check(self)
        for name in ("c1", "c2"):
            lo, hi = getattr(self, f"{name}_min"), getattr(self, f"{name}_max")
            if lo > hi:
                raise ValueError(
                    f"{name}_min={lo!r} exceeds {name}_max={hi!r}: {name} is drawn from "
                    f"U[{name}_min, {name}_max], so {name}_min must be <= {name}_max "
                    "(SMPSO uses 1.5 and 2.5)"
                )

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)
