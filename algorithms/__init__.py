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
"""

from ._builtins import register_builtins
from ._registry import AlgorithmEntry, create, describe, names, register
from .mopso import MOPSO, PAPER, MOPSOConfig

__all__ = [
    "MOPSO",
    "PAPER",
    "AlgorithmEntry",
    "MOPSOConfig",
    "create",
    "describe",
    "names",
    "register",
]

register_builtins()
