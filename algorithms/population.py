"""The population size every optimiser takes, declared once.

``pop_size`` individuals (particles, weight vectors) are evaluated per generation. The same
rule holds for every registered optimiser (:mod:`algorithms._builtins`), for
:class:`~algorithms.mopso.config.MOPSOConfig` and for an experiment's ``pop``
(:mod:`benchmark.experiments.config`): at least two individuals (a tournament, a crossover or
a leader choice needs two), at most ten million.
"""

from __future__ import annotations

from typing import Any

from .core.options import check_value

#: the declaration (see :mod:`algorithms.core.options`) of ``pop_size``
POP_SIZE: dict[str, Any] = {
    "help": "individuals evaluated per generation (particles, weight vectors)",
    "int": (2, 10_000_000),
}


def check_pop_size(value: Any, name: str = "pop_size") -> int:
    """``value`` as an ``int`` if it is a valid population size, else ``ValueError``."""
    return int(check_value(name, value, POP_SIZE))
