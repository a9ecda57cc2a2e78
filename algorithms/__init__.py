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

from ._builtins import register_builtins
from ._registry import AlgorithmEntry, create, create_reference, describe, names, register
from .core.lazy import lazy_exports
from .mopso.config import PAPER, MOPSOConfig

if TYPE_CHECKING:
    from .mopso.algorithm import MOPSO

__all__ = [
    "MOPSO",
    "PAPER",
    "AlgorithmEntry",
    "MOPSOConfig",
    "create",
    "create_reference",
    "describe",
    "names",
    "register",
]

register_builtins()

__getattr__, __dir__ = lazy_exports(__name__, {"MOPSO": ".mopso.algorithm"}, __all__)
