"""Empirical attainment functions (EAF) of repeated runs (López-Ibáñez, Paquete & Stützle 2010).

A run *attains* an objective vector z when one of its points weakly dominates z (minimisation
throughout). Over n runs of an algorithm, the EAF at z is the share of runs that attain z; its
k-th attainment surface bounds the region attained by at least k runs: k = 1 is the best
surface, k = n the worst. The EAF difference of algorithms A and B at z is (share of A's runs
attaining z) − (share of B's runs attaining z), in [−1, 1]: positive where A attains more
often. Both are computed exactly by moocore (``eaf``, ``eafdiff``; two objectives), and are
returned as arrays ready to draw (:mod:`benchmark.figures.attainment` draws them).

Conventions:

* **Levels.** A percentile p over n runs is the level k = ceil(n·p/100) (exactly n·p/100 when
  that is an integer up to √ε), at least 1 — moocore's ``percentile2level``. So ``best`` (p = 0)
  is k = 1, ``median`` (p = 50) is k = ceil(n/2) (2 of 3, 2 of 4 runs), ``worst`` (p = 100) is
  k = n. :func:`attainment_level` is that map.
* **Runs without a feasible point** (empty arrays) attain nothing, yet they are runs: n counts
  them, so an empty run lowers the EAF everywhere. With e empty runs among n, no point is
  attained by more than n − e runs and every surface above that level is empty (0 points);
  in particular the worst surface is empty as soon as one run is. (moocore infers the runs from
  the set indices of the points, so it cannot see an empty run: the levels are mapped here, and
  :func:`eaf_difference` stands an unreachable point at (inf, inf) in for each empty run.)
* **Units.** Everything is in raw objective units: an EAF is invariant under any strictly
  increasing transformation of each objective (it only compares values objective by
  objective), so normalising would change the axes, not the picture. ``bounds``
  (:func:`default_bounds`, or your own) only closes the surfaces and the open-ended difference
  rectangles for drawing.
* **More than two objectives** (the robot problem has three): :func:`pairwise_surfaces` and
  :func:`pairwise_differences` work on each pair of objectives, from each run's
  non-dominated set in that pair (:func:`project`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import moocore
import numpy as np

#: the surfaces drawn by default, as percentiles: attained by 1 run, by ceil(n/2), by all n
SUMMARY_LEVELS: Mapping[str, float] = {"best": 0.0, "median": 50.0, "worst": 100.0}

#: the largest number of runs per side :func:`eaf_difference` builds when the two algorithms
#: have different numbers of runs (each side repeated up to the lowest common multiple)
MAX_BALANCED_RUNS = 240

Pair = tuple[int, int]
Bounds = tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class AttainmentSurface:
    """The boundary of the region attained by at least ``level`` of ``n_runs`` runs.

    ``points`` (k, 2): the surface's minimal points, the first objective ascending (so the
    second descending), in raw objective units; (0, 2) when no point is attained by that many
    runs (e.g. the worst surface when a run has no feasible point).
    """

    level: int
    n_runs: int
    points: np.ndarray


@dataclass(frozen=True)
class EAFDifference:
    """The EAF difference of algorithms A and B on one pair of objectives.

    The region attained by any run is tiled by ``r`` axis-parallel rectangles of constant
    difference: ``lower`` (r, 2) lower-left and ``upper`` (r, 2) upper-right corners (``inf``
    where a rectangle is open towards worse values), ``diff`` (r,) the share of A's ``n_a``
    runs attaining it minus the share of B's ``n_b`` runs, in [−1, 1] (rectangles of
    difference 0 are left out). ``grand_best`` / ``grand_worst`` (k, 2) are the attainment
    surfaces of the union of both algorithms' runs at level 1 and at level n_a + n_b;
    ``median_a`` / ``median_b`` each algorithm's median surface. Raw objective units.
    """

    objectives: Pair
    n_a: int
    n_b: int
    lower: np.ndarray
    upper: np.ndarray
    diff: np.ndarray
    grand_best: np.ndarray
    grand_worst: np.ndarray
    median_a: np.ndarray
    median_b: np.ndarray

    @property
    def a_better(self) -> np.ndarray:
        """Boolean mask (r,) of the rectangles A attains more often than B."""
        return self.diff > 0

    @property
    def b_better(self) -> np.ndarray:
        """Boolean mask (r,) of the rectangles B attains more often than A."""
        return self.diff < 0

    def clipped(self, upper: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners (r, 2) with every coordinate capped at ``upper`` (2,), the
        point beyond which nothing is drawn (open rectangles become finite)."""
        cap = np.asarray(upper, dtype=float)
        return np.minimum(self.lower, cap), np.minimum(self.upper, cap)


def attainment_level(percentile: float, n_runs: int) -> int:
    """The attainment level (1..n_runs) of ``percentile`` in [0, 100] over ``n_runs`` runs,
    as moocore maps them: ceil(n·p/100), or n·p/100 when that is an integer up to √ε, and at
    least 1 (``best`` = 0 → 1, ``median`` = 50 → ceil(n/2), ``worst`` = 100 → n)."""
    if n_runs < 1:
        raise ValueError(f"n_runs={n_runs}: an attainment level needs at least one run")
    if not 0.0 <= percentile <= 100.0:
        raise ValueError(f"percentile={percentile}: use a value in [0, 100]")
    x = n_runs * percentile / 100.0
    level = math.floor(x) if x - math.floor(x) <= math.sqrt(np.finfo(float).eps) else math.ceil(x)
    return max(1, level)


def objective_pairs(m: int) -> list[Pair]:
    """Every pair (i, j), i < j, of ``m`` objectives: [(0, 1)] for two, three pairs for three."""
    if m < 2:
        raise ValueError(f"{m} objective(s): attainment surfaces need at least two")
    return list(itertools.combinations(range(m), 2))


def project(runs: Sequence[np.ndarray], pair: Pair) -> list[np.ndarray]:
    """Each run's non-dominated set (k_i, 2) in objectives ``pair`` (duplicates removed); an
    empty run stays empty, (0, 2)."""
    i, j = pair
    out = []
    for f in _checked(runs):
        if not len(f):
            out.append(np.empty((0, 2)))
            continue
        if max(i, j) >= f.shape[1] or i == j:
            raise ValueError(f"objective pair {pair} of runs with {f.shape[1]} objectives")
        out.append(np.asarray(moocore.filter_dominated(f[:, [i, j]]), dtype=float))
    return out


def attainment_surface(runs: Sequence[np.ndarray], level: int) -> AttainmentSurface:
    """The ``level``-th attainment surface of ``runs``: a list of (n_i, 2) arrays of minimised
    objectives, one per run (n_i = 0 for a run without a feasible point, which counts as a run
    that attains nothing). ``level`` in 1..len(runs)."""
    checked = _checked(runs, m=2)
    n = len(checked)
    if not 1 <= level <= n:
        raise ValueError(f"level={level}: use 1..{n} (the number of runs)")
    return AttainmentSurface(level, n, _surface([f for f in checked if len(f)], level))


def attainment_surfaces(
    runs: Sequence[np.ndarray], levels: Mapping[str, float] = SUMMARY_LEVELS
) -> dict[str, AttainmentSurface]:
    """Named surfaces of ``runs`` (a list of (n_i, 2) arrays, one per run, empty ones
    included): ``levels`` maps a name to a percentile (default best, median, worst), turned
    into a level over *all* runs by :func:`attainment_level`."""
    n = len(_checked(runs, m=2))
    return {name: attainment_surface(runs, attainment_level(p, n)) for name, p in levels.items()}


def pairwise_surfaces(
    runs: Sequence[np.ndarray],
    levels: Mapping[str, float] = SUMMARY_LEVELS,
    *,
    m: int | None = None,
) -> dict[Pair, dict[str, AttainmentSurface]]:
    """:func:`attainment_surfaces` on every pair of objectives of ``runs`` (a list of
    (n_i, m) arrays, m ≥ 2), from each run's non-dominated set in that pair. ``m`` is needed
    only when no run has a point (then every surface is empty)."""
    m = _n_objectives(_checked(runs), m)
    return {pair: attainment_surfaces(project(runs, pair), levels) for pair in objective_pairs(m)}


def eaf_difference(
    a: Sequence[np.ndarray], b: Sequence[np.ndarray], objectives: Pair = (0, 1)
) -> EAFDifference:
    """The EAF difference of A's runs ``a`` and B's runs ``b`` (lists of (n_i, 2) arrays, one
    per run, empty ones included), labelled as objectives ``objectives``.

    moocore's ``eafdiff`` splits the runs it gets in two equal halves; when A and B have
    different numbers of runs, each side is repeated up to their lowest common multiple (which
    leaves every share unchanged), at most :data:`MAX_BALANCED_RUNS` runs a side."""
    ca, cb = _checked(a, m=2), _checked(b, m=2)
    if not ca or not cb:
        raise ValueError(f"an EAF difference needs runs on both sides ({len(ca)} and {len(cb)})")
    na, nb = len(ca), len(cb)
    full = [f for f in (*ca, *cb) if len(f)]
    median_a = _surface([f for f in ca if len(f)], attainment_level(50.0, na))
    median_b = _surface([f for f in cb if len(f)], attainment_level(50.0, nb))
    grand_best, grand_worst = _surface(full, 1), _surface(full, na + nb)
    if not full:  # nothing attained at all: no difference anywhere
        lower = upper = np.empty((0, 2))
        diff = np.empty(0)
    else:
        lower, upper, diff = _rectangles(ca, cb)
    return EAFDifference(
        objectives, na, nb, lower, upper, diff, grand_best, grand_worst, median_a, median_b
    )


def pairwise_differences(
    a: Sequence[np.ndarray], b: Sequence[np.ndarray], *, m: int | None = None
) -> dict[Pair, EAFDifference]:
    """:func:`eaf_difference` on every pair of objectives of A's and B's runs (lists of
    (n_i, m) arrays, m ≥ 2), from each run's non-dominated set in that pair. ``m`` is needed
    only when a side has no point at all."""
    ma, mb = _n_objectives(_checked(a), m), _n_objectives(_checked(b), m)
    if ma != mb:
        raise ValueError(f"A's runs have {ma} objectives, B's {mb}")
    return {
        pair: eaf_difference(project(a, pair), project(b, pair), pair)
        for pair in objective_pairs(ma)
    }


def default_bounds(*groups: Sequence[np.ndarray], margin: float = 0.05) -> Bounds:
    """(lower, upper), each (m,): the range of every point of every run in ``groups`` widened
    by ``margin`` of the range on each side (1 where the range is 0), so that a surface's last
    step is visible. Raw objective units; ``ValueError`` when there is no point at all."""
    parts = [f for runs in groups for f in _checked(runs) if len(f)]
    if not parts:
        raise ValueError("no run has a feasible point: nothing to bound")
    allf = np.vstack(parts)
    lo, hi = allf.min(axis=0), allf.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return lo - margin * span, hi + margin * span


# --- internals ---------------------------------------------------------------------------------
def _checked(runs: Sequence[np.ndarray], m: int | None = None) -> list[np.ndarray]:
    """The runs as float arrays (n_i, m_i); an empty run, whatever its shape, as (0, m)."""
    out = []
    for k, f in enumerate(runs):
        arr = np.asarray(f, dtype=float)
        if arr.size == 0:
            out.append(np.empty((0, m if m is not None else 0)))
            continue
        if arr.ndim != 2:
            raise ValueError(f"run {k}: objectives of shape {arr.shape}; use (n, m)")
        if m is not None and arr.shape[1] != m:
            raise ValueError(
                f"run {k} has {arr.shape[1]} objectives; this needs {m} (use the pairwise_* "
                "functions or project())"
            )
        if not np.isfinite(arr).all():
            raise ValueError(f"run {k} has non-finite objective values")
        out.append(arr)
    widths = {f.shape[1] for f in out if len(f)}
    if len(widths) > 1:
        raise ValueError(f"runs with different numbers of objectives: {sorted(widths)}")
    return out


def _n_objectives(runs: list[np.ndarray], m: int | None = None) -> int:
    widths = {f.shape[1] for f in runs if len(f)}
    if m is not None and widths - {m}:
        raise ValueError(f"runs with {widths.pop()} objectives where m={m}")
    if m is not None:
        return m
    if not widths:
        raise ValueError("no run has a feasible point: pass m, the number of objectives")
    return widths.pop()


def _stacked(runs: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """All points (N, 2) and their run index (N,), grouped by run: moocore reads the runs as
    contiguous blocks and silently mixes them up otherwise."""
    points = np.vstack(runs)
    sets = np.repeat(np.arange(1, len(runs) + 1), [len(f) for f in runs])
    return points, sets


def _surface(nonempty: list[np.ndarray], level: int) -> np.ndarray:
    """The level-``level`` surface (k, 2) of the runs with points; empty runs only change
    which level a percentile means, so they are left out here."""
    if level > len(nonempty):
        return np.empty((0, 2))
    points, sets = _stacked(nonempty)
    # a percentile that moocore maps back to exactly this level over the non-empty runs
    out = moocore.eaf(points, sets, percentiles=[100.0 * level / len(nonempty)])
    surface = np.asarray(out[:, :2], dtype=float)
    return surface[np.lexsort((-surface[:, 1], surface[:, 0]))]


def _rectangles(
    a: list[np.ndarray], b: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    na, nb = len(a), len(b)
    runs = math.lcm(na, nb)
    if runs > MAX_BALANCED_RUNS:
        raise ValueError(
            f"{na} runs of A and {nb} of B: balancing them needs {runs} runs a side (more "
            f"than {MAX_BALANCED_RUNS}); compare equal numbers of runs"
        )
    # moocore drops a run without points; an unreachable point keeps it counted
    ghost = np.array([[np.inf, np.inf]])
    sides = [[f if len(f) else ghost for f in side] * (runs // len(side)) for side in (a, b)]
    x, y = (np.column_stack(_stacked(side)) for side in sides)
    # intervals = runs a side makes moocore's value the difference in counts of runs
    rect = np.asarray(moocore.eafdiff(x, y, intervals=runs, rectangles=True), dtype=float)
    rect = np.unique(rect, axis=0)  # moocore may repeat rows
    lower, upper, diff = rect[:, 0:2], rect[:, 2:4], rect[:, 4] / runs
    keep = (diff != 0) & np.isfinite(lower).all(axis=1) & (lower < upper).all(axis=1)
    return lower[keep], upper[keep], diff[keep]
