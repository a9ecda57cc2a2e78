"""The one rule for "inside the box": a decision value may pass a bound by a relative 1e-12
(rounding in an optimiser's arithmetic), no more. The contract kit checks evaluated points
with it, and the ask/tell adapter checks what an outside optimiser asks for."""

from __future__ import annotations

import numpy as np

#: the tolerance past a bound, relative to max(1, |bound|)
BOUND_SLACK = 1e-12


def outside_bounds(x: np.ndarray, xl: np.ndarray, xu: np.ndarray) -> np.ndarray:
    """(n, n_var) boolean: where the rows of ``x`` (n, n_var) lie beyond ``[xl, xu]``
    (each (n_var,)) by more than :data:`BOUND_SLACK` × max(1, |bound|)."""
    xl, xu = np.asarray(xl, dtype=float), np.asarray(xu, dtype=float)
    slack = BOUND_SLACK * np.maximum(1.0, np.maximum(np.abs(xl), np.abs(xu)))
    return (x < xl - slack) | (x > xu + slack)
