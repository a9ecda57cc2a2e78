"""Deprecated: the comparison's tables are :mod:`benchmark.analysis.comparison` (their printing
is our docs' business, ``studies/comparison.py`` in a checkout). Forwarded for one release."""

import warnings

from ..analysis.comparison import (
    comparison_table,
    run_seconds,
    suite_comparison_table,
    timed_runs,
)

__all__ = ["comparison_table", "run_seconds", "suite_comparison_table", "timed_runs"]

warnings.warn(
    "benchmark.studies.comparison is deprecated; import benchmark.analysis.comparison",
    DeprecationWarning,
    stacklevel=2,
)
