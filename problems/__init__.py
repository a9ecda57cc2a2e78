"""Benchmark problems: the paper's trajectory-planning MOP and the ZDT/DTLZ test suites.

``get_problem(name, **options)`` builds a pymoo ``Problem`` with a vectorised ``_evaluate``;
``names()`` lists the registered ones, ``describe(name)`` gives an entry's facts, and
``register(name, factory, ...)`` adds your own. ``problems.testing`` holds the contract
checks a plug-in's own tests can call.
"""

from ._builtins import register_builtins
from ._registry import ProblemEntry, describe, get_problem, names, register

__all__ = ["ProblemEntry", "describe", "get_problem", "names", "register"]

register_builtins()
