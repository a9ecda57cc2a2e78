"""COCO's target precisions for the hypervolume gap, and the gap itself (docs/runtimes.md).

The quality of a run's archive after ``e`` evaluations is its **hypervolume gap** to the
problem's reference set::

    gap(e) = hv(reference) − hv(archive after e evaluations)

with COCO's bbob-biobj normalisation (:data:`benchmark.indicators.NORMALISATION`): every
objective is mapped so that the reference set's ideal is 0 and its nadir is 1, the
hypervolume is taken with the nadir (1, …, 1) as the reference point, so hv(reference) ≤ 1,
and an archive none of whose points dominates the nadir scores minus its smallest distance to
the region that does (:func:`benchmark.indicators.normalised_hypervolume`). A gap is then a
volume in units of the ideal–nadir box, one target means the same on every problem, and
progress before the first point inside the box is measured: a gap above hv(reference) is an
archive still outside, its distance added.

:data:`TARGETS` are the 58 target precisions of COCO's ``bbob-biobj`` performance assessment
(Brockhoff, Tušar, Auger, Hansen: "Biobjective performance assessment with the COCO
platform", 2016, section "Target precision values"): the 51 values 10^0, 10^-0.1, …, 10^-5,
then 0, then the six negative values −10^-5, −10^-4.8, −10^-4.6, −10^-4.4, −10^-4.2, −10^-4.
A run reaches target ``t`` at the first evaluation ``e`` whose archive has ``gap(e) <= t``.

A negative gap means the archive dominates part of the space the reference set does not:
the reference is a finite approximation (a sampled analytic front or the union of a
reference campaign), which a run can beat. Negative targets are then reached like any other;
nothing is clipped. An archive that is still empty (no feasible point yet) reaches no target
at all; the first feasible point reaches the targets at or above its own gap, which is
hv(reference) plus its distance when it lies outside the box.
"""

from __future__ import annotations

import numpy as np

from .. import indicators

__all__ = ["TARGETS", "hypervolume_gap", "reference_hypervolume", "target_label"]

#: the 58 target precisions, easiest first: 10^0 … 10^-5 by 0.1 decades, 0, −10^-5 … −10^-4
TARGETS: np.ndarray = np.concatenate(
    [
        10.0 ** -np.round(np.arange(0, 51) / 10, 1),
        [0.0],
        -(10.0 ** -np.round(np.arange(50, 39, -2) / 10, 1)),
    ]
)
TARGETS.setflags(write=False)


def target_label(target: float) -> str:
    """A short label of a target precision: ``1e-2.3``, ``0``, ``-1e-4.8``."""
    if target == 0:
        return "0"
    exponent = round(float(np.log10(abs(target))), 1)
    sign = "-" if target < 0 else ""
    text = f"{exponent:.1f}".removesuffix(".0")
    return f"{sign}1e{text}"


def reference_hypervolume(points: np.ndarray, ideal: np.ndarray, nadir: np.ndarray) -> float:
    """hv of the reference set ``points`` (r, m) normalised by its ``ideal`` and ``nadir``
    (each (m,)) at ``REF_POINT`` — the ``hv`` of a reference set, for one that lacks it."""
    pts = np.asarray(points, dtype=float)
    if len(pts) == 0:
        return 0.0
    return indicators.normalised_hypervolume(indicators.normalize(pts, ideal, nadir))


def hypervolume_gap(
    front: np.ndarray, ideal: np.ndarray, nadir: np.ndarray, reference_hv: float
) -> float:
    """gap = ``reference_hv`` − hv of ``front`` (n, m, raw objectives) normalised by
    ``ideal`` and ``nadir``; ``reference_hv`` for an empty front."""
    f = np.asarray(front, dtype=float)
    if len(f) == 0:
        return float(reference_hv)
    return float(reference_hv) - indicators.normalised_hypervolume(
        indicators.normalize(f, ideal, nadir)
    )
