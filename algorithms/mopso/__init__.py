"""The paper's MOPSO: configuration, repository and the pymoo algorithm.

The configuration is plain data and imported with the package; the algorithm and the
repository (pymoo, moocore) are imported on first use of their names (PEP 562), so reading
the options of the registry's MOPSO entries imports neither.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..core.lazy import lazy_exports
from .config import PAPER, MOPSOConfig, constriction_factor

if TYPE_CHECKING:
    from .algorithm import MOPSO, constrained_dominates
    from .repository import Repository, trim_to_capacity

__all__ = [
    "MOPSO",
    "PAPER",
    "MOPSOConfig",
    "Repository",
    "constrained_dominates",
    "constriction_factor",
    "trim_to_capacity",
]

#: the names loaded on first use, and their module
_LAZY = {
    "MOPSO": ".algorithm",
    "constrained_dominates": ".algorithm",
    "Repository": ".repository",
    "trim_to_capacity": ".repository",
}

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, __all__)
