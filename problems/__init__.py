"""Benchmark problems: the paper's trajectory-planning MOP and pymoo's test suites.

``get_problem(name, **options)`` builds a pymoo ``Problem`` with a vectorised ``_evaluate``;
``names()`` lists the registered ones, ``describe(name)`` gives an entry's facts, and
``register(name, factory, ...)`` adds your own. A *suite* is an ordered list of problem
configurations run together (``suite_names()``, ``describe_suite(name)``,
``suite_members(name)``, ``register_suite(name, members)``; built-ins: ``zdt``, ``dtlz``,
``wfg``, ``mw``, ``dascmop``, ``cdtlz`` and the robot suite ``trajectory-v1``). ``problems.testing`` holds the contract checks a
plug-in's own tests can call.
"""

from . import _builtins  # noqa: F401  (the built-in problems and suites, registered on first use)
from ._registry import ProblemEntry, describe, get_problem, names, register, unregister
from ._suite_registry import (
    SuiteEntry,
    SuiteMember,
    describe_suite,
    register_suite,
    suite_members,
    suite_names,
)

__all__ = [
    "ProblemEntry",
    "SuiteEntry",
    "SuiteMember",
    "describe",
    "describe_suite",
    "evaluator_builds",
    "get_problem",
    "names",
    "register",
    "register_suite",
    "suite_members",
    "suite_names",
    "unregister",
]


def evaluator_builds() -> dict[str, int]:
    """The compiled evaluator libraries this process built (``compiled``) and found in a
    cache (``loaded``) so far; empty when no robot problem was built here. Asking costs no
    import: the toolchain (and CasADi) is only read when a robot problem has loaded it."""
    import sys

    toolchain = sys.modules.get("problems.planning.toolchain")
    return {} if toolchain is None else toolchain.build_counts()
