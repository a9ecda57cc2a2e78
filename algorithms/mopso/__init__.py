"""The paper's MOPSO: configuration, repository and the pymoo algorithm.

The configuration is plain data and imported with the package; the algorithm and the
repository (pymoo, moocore) are imported on first use of their names (PEP 562), so reading
the options of the registry's MOPSO entries imports neither.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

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


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
