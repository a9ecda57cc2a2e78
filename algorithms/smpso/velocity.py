"""The two formulas that make SMPSO (Nebro et al. 2009) "speed-constrained": the
constriction coefficient and the velocity clamp."""

from __future__ import annotations

import numpy as np


def constriction_coefficient(c1: np.ndarray | float, c2: np.ndarray | float) -> np.ndarray:
    """SMPSO's χ for learning factors ``c1``, ``c2`` (arrays broadcast; result as an array).

    With φ = c1 + c2: χ = 2 / (2 − φ − √(φ² − 4φ)) when φ > 4, else χ = 1 (Nebro et al. 2009,
    Eq. 3, as jMetal computes it). Note the sign: for φ > 4 the denominator is negative, so χ
    lies in (−1, 0); e.g. φ = 4.1 gives χ = −0.7298 (Clerc's |χ| for 2.05 + 2.05). jMetal and
    jMetalPy use this signed value, and the published SMPSO results come from it.
    """
    phi = np.asarray(c1, dtype=float) + np.asarray(c2, dtype=float)
    with np.errstate(invalid="ignore"):
        root = np.sqrt(np.maximum(phi * phi - 4.0 * phi, 0.0))
        chi = 2.0 / (2.0 - phi - root)
    return np.where(phi > 4.0, chi, 1.0)


def velocity_limit(xl: np.ndarray, xu: np.ndarray) -> np.ndarray:
    """δ_j = (xu_j − xl_j) / 2, (n_var,): every velocity component is clamped to [−δ_j, δ_j]."""
    return (np.asarray(xu, dtype=float) - np.asarray(xl, dtype=float)) / 2.0


def clamp_velocity(v: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``v`` (n, n_var) with each component j clamped to [−δ_j, δ_j]."""
    return np.minimum(np.maximum(v, -delta), delta)
