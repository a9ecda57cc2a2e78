"""Numbers recomputed on another CPU: equal, equal but for the last bits, or different.

NumPy picks its vectorised ``sin``, ``cos``, ``exp``, ``log``, ``power`` … at run time for the
instruction set of the CPU (SSE, AVX2, AVX-512), and the variants round differently in the
last bit or two. A value computed through them (an analytic Pareto front, a hypervolume of
such a front) is therefore a property of the CPU in its last bits: stored on one machine and
recomputed on another, it may differ by a few units in the last place (ulp) without anything
being wrong. Measured: WFG1's sampled front computed with AVX-512 and with AVX2 differs in 40
of its 15,000 values, by at most 1.5 ulp of the objective's scale (its largest magnitude).

:func:`compare` tells that apart from a real change (another formula, another sampling,
another pymoo): each value may lie within :data:`ULP_TOLERANCE` ulp of its column's scale
from the stored one; non-finite values, the shape and the order must match exactly.

Compiled code of our own (the CasADi evaluator's C and SIMD paths) does not go through NumPy's
dispatch and stays bit-identical across its paths on one machine; its checks stay exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: how far (in ulp of the column's largest magnitude) a recomputed value may lie from the
#: stored one and still be the same number computed on another CPU
ULP_TOLERANCE = 4


@dataclass(frozen=True)
class Comparison:
    """Stored against recomputed values. ``state`` is ``"identical"`` (bit for bit),
    ``"last bits"`` (``n_differing`` of ``n_values`` differ, by at most ``max_ulps`` ulp of
    their column's scale, within the tolerance) or ``"different"`` (``why`` says how)."""

    state: str
    n_values: int
    n_differing: int = 0
    max_ulps: float = 0.0
    why: str = ""

    @property
    def same(self) -> bool:
        """Whether the recomputed values are the stored ones (up to the last bits)."""
        return self.state != "different"

    def describe(self) -> str:
        """One phrase for a report line."""
        if self.state == "identical":
            return "identical"
        if self.state == "last bits":
            return (
                f"differs in the last bits ({self.n_differing:,} of {self.n_values:,} values, "
                f"at most {self.max_ulps:.1f} ulp; tolerance {ULP_TOLERANCE} ulp)"
            )
        return f"differs: {self.why}"


def compare(stored: np.ndarray, recomputed: np.ndarray, ulps: float = ULP_TOLERANCE) -> Comparison:
    """Compare ``stored`` with ``recomputed`` (arrays of one shape). For (n, m) points the
    scale of each of the m columns is its largest finite magnitude in ``stored``; a 1-D
    array is a column per value (plain ulp)."""
    a = np.atleast_1d(np.asarray(stored, dtype=float))
    b = np.atleast_1d(np.asarray(recomputed, dtype=float))
    if a.shape != b.shape:
        return Comparison("different", a.size, why=f"shape {b.shape} instead of {a.shape}")
    finite = np.isfinite(a)
    same_special = np.array_equal(a[~finite], b[~finite], equal_nan=True)
    if not same_special or not np.isfinite(b[finite]).all():
        return Comparison("different", a.size, why="the non-finite values are not the same")
    if np.array_equal(a, b, equal_nan=True):
        return Comparison("identical", a.size)
    columns = a.reshape(a.shape[0], -1) if a.ndim > 1 else a.reshape(-1, 1)
    scale = np.max(np.where(np.isfinite(columns), np.abs(columns), 0.0), axis=0, initial=0.0)
    unit = np.spacing(np.broadcast_to(scale, columns.shape))
    gap = np.abs(columns - (b.reshape(columns.shape)))
    distance = np.where(np.isfinite(columns), gap / unit, 0.0)
    worst = float(distance.max())
    n = int((gap[np.isfinite(columns)] > 0).sum())
    if worst > ulps:
        return Comparison(
            "different", a.size, n, worst, f"{n:,} of {a.size:,} values, by up to {worst:.3g} ulp"
        )
    return Comparison("last bits", a.size, n, worst)
