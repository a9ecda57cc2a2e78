"""Quality indicators for sets of minimised objective vectors (docs/spec.md §8).

Every function takes ``F`` an (n, m) array of objective vectors (minimised) and, where a
reference is needed, ``reference`` an (r, m) array (e.g. a Pareto front). None of them
normalises: call :func:`normalize` first (the report does, with the reference set's ideal and
nadir points).

* :func:`hypervolume` — exact, by moocore; larger is better; Pareto compliant.
* :func:`hypervolume_or_distance` — COCO's bbob-biobj quality: the hypervolume at the
  reference point when some point dominates it, else minus the distance to the region that
  dominates it; larger is better; Pareto compliant.
* :func:`igd_plus` — inverted generational distance plus (Ishibuchi et al. 2015), by moocore;
  smaller is better; weakly Pareto compliant.
* :func:`spread` — Deb's Δ (Deb et al. 2002), two objectives only; smaller is better.
* :func:`generalized_spread` — Δ* (Zhou et al. 2006) with jMetal's conventions, any number of
  objectives; smaller is better.
* :func:`spacing` — Schott's spacing (Manhattan nearest neighbours, divided by n − 1).

Spread indicators measure distribution only and are **not** Pareto compliant: a set can be
better spread and dominated. Read them next to hypervolume and IGD+. Δ and Δ* are
NaN (undefined) for a set with fewer than two distinct points.
"""

from __future__ import annotations

import moocore
import numpy as np

__all__ = [
    "distance_to_dominating",
    "generalized_spread",
    "hypervolume",
    "hypervolume_or_distance",
    "igd_plus",
    "normalize",
    "spacing",
    "spread",
]


def _as_set(f: np.ndarray, name: str = "F") -> np.ndarray:
    arr = np.asarray(f, dtype=float)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2:
        raise ValueError(
            f"{name} must be an (n, m) array of objective vectors; got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains non-finite values")
    return arr


def normalize(F: np.ndarray, ideal: np.ndarray, nadir: np.ndarray) -> np.ndarray:
    """f' = (f − ideal) / (nadir − ideal) per objective, (n, m); an objective with
    nadir == ideal is only shifted."""
    f = np.asarray(F, dtype=float)
    lo, hi = np.asarray(ideal, dtype=float), np.asarray(nadir, dtype=float)
    span = hi - lo
    return (f - lo) / np.where(span > 0, span, 1.0)


def hypervolume(F: np.ndarray, ref_point: np.ndarray) -> float:
    """Volume dominated by ``F`` (n, m) and bounded by ``ref_point`` (m,); points that do not
    strictly dominate the reference point contribute nothing. 0 for an empty set."""
    ref = np.asarray(ref_point, dtype=float).ravel()
    f = np.asarray(F, dtype=float).reshape(-1, len(ref))
    f = f[(f < ref).all(axis=1)]
    if len(f) == 0:
        return 0.0
    return float(moocore.hypervolume(f, ref=ref))


def distance_to_dominating(F: np.ndarray, ref_point: np.ndarray) -> np.ndarray:
    """Per point of ``F`` (n, m), its Euclidean distance to the region of points that weakly
    dominate ``ref_point`` (m,), ‖max(f − ref, 0)‖: 0 for a point inside, (n,)."""
    ref = np.asarray(ref_point, dtype=float).ravel()
    f = np.asarray(F, dtype=float).reshape(-1, len(ref))
    return np.sqrt((np.maximum(f - ref, 0.0) ** 2).sum(axis=1))


def hypervolume_or_distance(F: np.ndarray, ref_point: np.ndarray) -> float:
    """COCO's bbob-biobj quality of ``F`` (n, m, normalised, n ≥ 1) against ``ref_point``
    (m,): the hypervolume bounded by ``ref_point`` when a point strictly dominates it, else
    minus the smallest :func:`distance_to_dominating` of a point (≤ 0).

    The value is continuous (a point reaching the region has distance 0 and volume 0) and
    never decreases as points are added, so progress before the first point inside the box
    counts too (Brockhoff, Tušar, Auger and Hansen, "Using well-understood single-objective
    functions in multiobjective black-box optimization test suites", 2016/2022, bbob-biobj's
    indicator). COCO measures the distance to the box [ideal, nadir]; here it is to the region
    that dominates the nadir, so a point better than a finite reference's ideal in one
    objective is not pushed away by it.
    """
    ref = np.asarray(ref_point, dtype=float).ravel()
    f = np.asarray(F, dtype=float).reshape(-1, len(ref))
    if len(f) == 0:
        raise ValueError("the quality of an empty set is undefined (it has no point)")
    if (f < ref).all(axis=1).any():
        return hypervolume(f, ref)
    return -float(distance_to_dominating(f, ref).min())


def igd_plus(F: np.ndarray, reference: np.ndarray) -> float:
    """Mean over reference points of the distance to the nearest point of ``F`` counting only
    the objectives in which that point is worse: mean_r min_x ‖max(x − r, 0)‖."""
    f = _as_set(F)
    ref = _as_set(reference, "reference")
    return float(moocore.igd_plus(f, ref=ref))


def _extremes_first_last(reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.lexsort((reference[:, 1], reference[:, 0]))
    return reference[order[0]], reference[order[-1]]


def spread(F: np.ndarray, reference: np.ndarray) -> float:
    """Deb's Δ for two objectives: (d_f + d_l + Σ|d_i − d̄|) / (d_f + d_l + (n − 1) d̄).

    ``F`` (n, 2) with duplicates removed and sorted by f1 gives consecutive Euclidean gaps d_i
    (mean d̄); d_f and d_l are the distances from the reference front's (r, 2) extremes
    (smallest and largest f1) to the first and last point of ``F``. 0 is a perfectly even set
    that reaches both extremes. Returns NaN ("undefined", as :func:`generalized_spread` does)
    for fewer than two distinct points: no gap exists.
    """
    f = _as_set(F)
    ref = _as_set(reference, "reference")
    if f.shape[1] != 2 or ref.shape[1] != 2:
        raise ValueError("spread (Deb's Δ) is defined for two objectives; use generalized_spread")
    f = np.unique(f, axis=0)
    if len(f) < 2:
        return float("nan")
    f = f[np.lexsort((f[:, 1], f[:, 0]))]
    first, last = _extremes_first_last(ref)
    d_f = float(np.linalg.norm(f[0] - first))
    d_l = float(np.linalg.norm(f[-1] - last))
    gaps = np.linalg.norm(np.diff(f, axis=0), axis=1)
    mean = gaps.mean()
    return float((d_f + d_l + np.abs(gaps - mean).sum()) / (d_f + d_l + (len(f) - 1) * mean))


def generalized_spread(F: np.ndarray, reference: np.ndarray) -> float:
    """Zhou et al.'s Δ* = (Σ_k d(e_k, S) + Σ_X |d(X, S) − d̄|) / (Σ_k d(e_k, S) + |S| d̄).

    e_k is the reference point with the largest k-th objective; d(e_k, S) its distance to the
    nearest point of S; d(X, S) the distance from X to the nearest *other* point of S (zero
    distances, i.e. duplicates, skipped); d̄ their mean. ``F`` is (n, m), ``reference``
    (r, m). Returns NaN ("undefined", as :func:`spread` does) for fewer than two distinct
    points: no neighbour distance exists.
    """
    s = _as_set(F)
    ref = _as_set(reference, "reference")
    if s.shape[1] != ref.shape[1]:
        raise ValueError(f"F has {s.shape[1]} objectives but reference has {ref.shape[1]}")
    s = np.unique(s, axis=0)
    if len(s) < 2:
        return float("nan")
    from scipy.spatial.distance import cdist  # SciPy's import is most of `bench list`'s time

    extremes = ref[np.argmax(ref, axis=0)]
    d_ext = cdist(extremes, s).min(axis=1).sum()
    dist = cdist(s, s)
    dist[dist == 0] = np.inf  # self and duplicates
    nearest = dist.min(axis=1)
    mean = nearest.mean()
    denom = d_ext + len(s) * mean
    return float((d_ext + np.abs(nearest - mean).sum()) / denom) if denom > 0 else 0.0


def spacing(F: np.ndarray) -> float:
    """Schott's spacing: sqrt(Σ (d̄ − d_i)² / (n − 1)) with d_i the Manhattan distance to the
    nearest other point (pymoo's ``SpacingIndicator`` divides by n instead)."""
    f = _as_set(F)
    if len(f) < 2:
        return 0.0
    from scipy.spatial.distance import cdist  # (as in generalized_spread)

    dist = cdist(f, f, metric="cityblock")
    np.fill_diagonal(dist, np.inf)
    d = dist.min(axis=1)
    return float(np.sqrt(((d - d.mean()) ** 2).sum() / (len(f) - 1)))
