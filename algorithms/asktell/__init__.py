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

from typing import TYPE_CHECKING

from ..core.lazy import lazy_exports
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

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, __all__)
