"""Optimisers: the paper's MOPSO and a registry of pymoo peers.

``create(name, **options)`` returns a fresh pymoo algorithm; ``names()`` lists the registered
ones and ``describe(name)`` gives an entry's facts (description, constraint handling,
options, tags, origin). ``register(name, factory, ...)`` adds your own:

.. code-block:: python

    import algorithms
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.operators.crossover.sbx import SBX

    def make(pop_size=100, eta=20):
        return NSGA2(pop_size=pop_size, crossover=SBX(eta=eta))

    algorithms.register("my-nsga2", make, description="NSGA-II with SBX eta as an option")
    algorithms.create("my-nsga2", pop_size=50, eta=10)

``algorithms.testing`` holds the contract checks a plug-in's own tests can call.

Importing the package registers the built-ins without importing any optimiser (a factory
imports its algorithm when called), and ``MOPSO`` is loaded on first use (PEP 562), so
listing the registry stays light.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._builtins import FAMILIES
from ._registry import (
    AlgorithmEntry,
    create,
    create_reference,
    describe,
    names,
    register,
    unregister,
)
from .core.lazy import lazy_exports
from .mopso.config import PAPER, MOPSOConfig


def family(name: str) -> str | None:
    """The family of optimiser ``name`` (one of :data:`FAMILIES`, read from its registry tags),
    or ``None`` for a plug-in that states none."""
    tags = describe(name).tags
    return next((f for f in FAMILIES if f in tags), None)


if TYPE_CHECKING:
    from ._adapters import BudgetedGA
    from .mopso.algorithm import MOPSO

__all__ = [
    "FAMILIES",
    "MOPSO",
    "PAPER",
    "AlgorithmEntry",
    "BudgetedGA",
    "MOPSOConfig",
    "create",
    "create_reference",
    "describe",
    "family",
    "names",
    "register",
    "unregister",
]

__getattr__, __dir__ = lazy_exports(
    __name__, {"MOPSO": ".mopso.algorithm", "BudgetedGA": "._adapters"}, __all__
)
