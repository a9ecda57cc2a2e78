"""Optimisers from outside pymoo through one ask/tell seam.

:class:`AskTellAlgorithm` wraps any object with ``ask(n) -> (n, n_var) array`` and
``tell(x, f, g)`` (the :class:`AskTell` protocol) as a pymoo ``Algorithm``: it asks a batch,
evaluates it in one ``evaluate`` call, tells F and G back, never evaluates past the budget,
seeds the optimiser from the run's seed (:class:`SearchSpace` ``.seed``) and reports the
feasible non-dominated set of everything evaluated. Rows that are not a finite (n, n_var)
array inside the bounds raise :class:`OptimizerOutputError`. The registry's ``optuna-*`` and
``ng-*`` entries are built on it (``pip install 'trajbench[outside]'``); docs/outside.md
shows a plug-in in a dozen lines.

The algorithm (pymoo, moocore) is imported on first use of its name (PEP 562), so that
registering the entries stays light.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._libraries import OutsideLibraryMissing
from .protocol import AskTell, SearchSpace

if TYPE_CHECKING:
    from .algorithm import AskTellAlgorithm, OptimizerOutputError

__all__ = [
    "AskTell",
    "AskTellAlgorithm",
    "OptimizerOutputError",
    "OutsideLibraryMissing",
    "SearchSpace",
]

_LAZY = {"AskTellAlgorithm": ".algorithm", "OptimizerOutputError": ".algorithm"}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
