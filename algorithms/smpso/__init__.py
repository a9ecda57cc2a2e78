"""SMPSO (Nebro et al. 2009): configuration and the pymoo algorithm.

The configuration is plain data and imported with the package; the algorithm (pymoo, moocore)
is imported on first use of its name (PEP 562), so reading the registry's options imports
neither.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..core.lazy import lazy_exports
from .config import SMPSOConfig

if TYPE_CHECKING:
    from .algorithm import SMPSO, CrowdingArchive
    from .velocity import clamp_velocity, constriction_coefficient, velocity_limit

__all__ = [
    "SMPSO",
    "CrowdingArchive",
    "SMPSOConfig",
    "clamp_velocity",
    "constriction_coefficient",
    "velocity_limit",
]

#: the names loaded on first use, and their module
_LAZY = {
    "SMPSO": ".algorithm",
    "CrowdingArchive": ".algorithm",
    "clamp_velocity": ".velocity",
    "constriction_coefficient": ".velocity",
    "velocity_limit": ".velocity",
}

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, __all__)
