"""The benchmark: experiments, the run store, indicators, statistics, figures and the CLI.

The Python API (the ``bench`` command calls the same functions)::

    from benchmark import Experiment, run_experiment, open_results

    exp = Experiment(name="cmp", problems=["zdt1"], algorithms=["nsga2", ("mopso", {"c1": 2.0})],
                     seeds=5, budget=5000)
    results = run_experiment(exp, jobs=2)
    results.summary()                 # pandas: median, IQR, tests, ranks per indicator
    results.plot_fronts()             # a matplotlib Figure

Plug-ins: :func:`algorithms.register`, :func:`problems.register`,
:func:`benchmark.indicators.register`, entry points (``trajbench.algorithms``,
``trajbench.problems``, ``trajbench.indicators``) or ``module:callable`` names; see
:mod:`benchmark.plugins`.
"""

from .api import open_results, run_experiment
from .experiments.config import ConfigError, Experiment
from .plugins import PluginError
from .results import Results
from .store import StoreError

__all__ = [
    "ConfigError",
    "Experiment",
    "PluginError",
    "Results",
    "StoreError",
    "open_results",
    "run_experiment",
]
