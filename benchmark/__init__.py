"""The benchmark: experiments, the run store, indicators, statistics, figures and the CLI.

The Python API (the ``bench`` command calls the same functions)::

    from benchmark import Experiment, run_experiment, open_results

    exp = Experiment(name="cmp", problems=["zdt1"], algorithms=["nsga2", ("mopso", {"c1": 2.0})],
                     seeds=5, budget=5000)
    results = run_experiment(exp, jobs=2)
    results.summary()                 # pandas: median, IQR, tests, ranks per indicator
    views.fronts(results)             # a matplotlib Figure (from benchmark.figures import views)

Plug-ins: :func:`algorithms.register`, :func:`problems.register`,
:func:`benchmark.indicators.register`, entry points (``trajbench.algorithms``,
``trajbench.problems``, ``trajbench.indicators``) or ``module:callable`` names; see
:mod:`benchmark.plugins`.

The names below are loaded on first use (PEP 562), so ``import benchmark`` and the ``bench``
command's parser stay light: ``bench --help`` imports neither the optimisers nor CasADi,
pandas or matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .api import open_results, run_experiment
    from .experiments.config import Experiment
    from .experiments.options import ConfigError
    from .plugins import PluginError
    from .results import Results
    from .store import StoreError

#: public name -> the module that defines it (imported on first access)
_LAZY = {
    "ConfigError": ".experiments.options",
    "Experiment": ".experiments.config",
    "PluginError": ".plugins",
    "Results": ".results",
    "StoreError": ".store",
    "open_results": ".api",
    "run_experiment": ".api",
}

__all__ = [
    "ConfigError",
    "Experiment",
    "PluginError",
    "Results",
    "StoreError",
    "open_results",
    "run_experiment",
]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        # `benchmark.store` etc. as attributes, as when this package imported them eagerly
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise  # the submodule exists but something it imports is missing
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
