"""The ZDT and DTLZ problems with Pareto fronts computed locally (registered by
:mod:`problems.suites`, whose factories import this module when they build a problem).

Every problem here is a subclass of pymoo's own ZDT/DTLZ class, so ``_evaluate`` is pymoo's
vectorised implementation unchanged: ``problem.evaluate(X)`` maps an ``(n, n_var)`` array of
decision vectors inside ``[xl, xu]`` to an ``(n, n_obj)`` array ``F`` of objective values, all
of which are *minimised*.

What differs is the reference front. pymoo 0.6 downloads some front files at run time (the
3-objective DTLZ5, DTLZ6 and DTLZ7 fronts); here every front is built from the problem's
analytic optimum, without any file or network access, for any number of objectives:

* ZDT1/ZDT4: ``f2 = 1 - sqrt(f1)``, ZDT2: ``f2 = 1 - f1**2``, ZDT6: ``f2 = 1 - f1**2`` with
  ``f1`` in ``[0.2807753191..., 1]``, ZDT3: the non-dominated pieces of
  ``f2 = 1 - sqrt(f1) - f1 sin(10 pi f1)``.  Two-objective curves are sampled at equal arc
  length.
* DTLZ1: the simplex ``sum(f) = 0.5``; DTLZ2-4: the unit sphere ``|f| = 1`` (``f >= 0``), both
  from Das-Dennis reference directions.
* DTLZ5/DTLZ6: the degenerate curve reached with the distance variables at their optimum,
  ``f = (c**(M-2) cos(phi), c**(M-2) cos(phi), c**(M-3) cos(phi), ..., c cos(phi), sin(phi))``
  with ``c = 1/sqrt(2)`` and ``phi`` in ``[0, pi/2]``.  (For ``M >= 4`` this curve is Pareto
  optimal but, as Huband et al. (2006) showed, not the whole Pareto front.)
* DTLZ7: ``f_M = (1 + g)(M - sum_i f_i/(1 + g) (1 + sin(3 pi f_i)))`` with ``g = 1``, with
  ``f_1..f_{M-1}`` restricted to the non-dominated set of that one-dimensional trade-off,
  which makes the front ``2**(M-1)`` disconnected pieces.

A problem's front is ``problem.pareto_front()`` (a default size per number of objectives, see
:func:`default_front_size`) or ``problem.pareto_front(n_pareto_points=n)``; unlike pymoo's
``pareto_front``, which caches only its first call, the result is cached per argument set.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any

import moocore
import numpy as np
from numpy.typing import NDArray
from pymoo.problems.many import dtlz as _dtlz
from pymoo.problems.multi import zdt as _zdt
from pymoo.util.ref_dirs import get_reference_directions
from scipy.optimize import brentq, minimize_scalar

FloatArray = NDArray[np.float64]

#: Largest ``n_pareto_points`` accepted.
MAX_FRONT_POINTS = 10_000_000

# Parameter-grid size used to locate non-dominated intervals and to measure arc length.
_FINE_GRID = 200_001
# Where a later piece of a disconnected front is first sampled, as a fraction of its length.
_OPEN_START = 1e-6
# Seed of the random sampling used for DTLZ7 when a grid would be too coarse (many objectives).
_DTLZ7_SEED = 20_061_101


def default_front_size(n_obj: int) -> int:
    """Number of points a front has when ``pareto_front()`` is called without a size.

    1000 points for 2 objectives, about 5000 for 3 and about 10 000 beyond. Fronts built from
    a lattice (DTLZ1-4, and DTLZ7 with 3 or more objectives) have at most this many points.
    """
    return {2: 1000, 3: 5000}.get(n_obj, 10_000)


# --------------------------------------------------------------------------------------------
# option validation


def check_int(option: str, value: Any, lo: int, hi: int, why: str = "") -> int:
    """``value`` as an ``int`` if it is an integer in ``[lo, hi]``, else ``ValueError``."""
    is_int = isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
    if not is_int or not lo <= value <= hi:
        raise ValueError(
            f"option {option!r} must be an integer in [{lo}, {hi}]{why}, got {value!r}"
        )
    return int(value)


def _front_size(n_pareto_points: Any, n_obj: int) -> int:
    if n_pareto_points is None:
        return default_front_size(n_obj)
    return check_int("n_pareto_points", n_pareto_points, 1, MAX_FRONT_POINTS)


# --------------------------------------------------------------------------------------------
# building blocks for the fronts


def _allocate(weights: Sequence[float], total: int) -> list[int]:
    """Split ``total`` into non-negative integers proportional to ``weights``.

    Largest-remainder rounding, so the counts add up to ``total`` exactly.
    """
    w = np.asarray(weights, dtype=float)
    share = total * w / w.sum()
    counts = np.floor(share).astype(int)
    order = np.argsort(-(share - counts), kind="stable")
    counts[order[: total - int(counts.sum())]] += 1
    return [int(c) for c in counts]


def _nondominated_intervals(
    h: Callable[[FloatArray], FloatArray], lo: float, hi: float
) -> list[tuple[float, float]]:
    """The parameter intervals on which the curve ``t -> (t, h(t))``, ``t`` in ``[lo, hi]``, is
    Pareto optimal when both coordinates are minimised.

    A point ``t`` is optimal iff ``h(t) < h(s)`` for every ``s < t``: the curve is optimal on
    its strictly decreasing stretches that go below everything seen before. Those stretches
    are found on a fine grid, then each end is refined: a stretch ends at a local minimum of
    ``h`` and the next one starts where ``h`` drops below that minimum again.
    """
    t = np.linspace(lo, hi, _FINE_GRID)
    v = h(t)
    best_before = np.minimum.accumulate(np.concatenate(([np.inf], v[:-1])))
    keep = np.concatenate(([False], v < best_before, [False])).astype(np.int8)
    starts = np.flatnonzero(np.diff(keep) == 1)
    stops = np.flatnonzero(np.diff(keep) == -1) - 1

    def h1(s: float) -> float:
        return float(h(np.array([s]))[0])

    intervals: list[tuple[float, float]] = []
    level = math.inf
    for i, j in zip(starts, stops, strict=True):
        if i == 0:
            start = lo
        elif h1(t[j]) < level <= h1(t[i - 1]):
            start = float(brentq(lambda s, lv=level: h1(s) - lv, t[i - 1], t[j], xtol=1e-15))
        else:  # a grid artefact: the stretch does not get below the refined minimum
            continue
        if j == len(t) - 1:
            stop = hi
        else:
            res = minimize_scalar(
                h1, bounds=(t[j - 1], t[j + 1]), method="bounded", options={"xatol": 1e-13}
            )
            stop = float(res.x)
        level = h1(stop)
        intervals.append((start, stop))
    return intervals


def _sample_curve(
    h: Callable[[FloatArray], FloatArray], intervals: Sequence[tuple[float, float]], n: int
) -> FloatArray:
    """``n`` points ``(t, h(t))`` spread at equal arc length over the given ``t`` intervals.

    Shape ``(n, 2)``. Points are shared among the intervals in proportion to their arc
    length. The first interval gets both end points; later ones (pieces found by
    ``_nondominated_intervals``) start a hair (``_OPEN_START`` of their length) after their
    start, where ``h`` only equals the previous piece's minimum, so the start itself is weakly
    dominated by that piece's end.
    """
    pieces: list[tuple[FloatArray, FloatArray]] = []
    for a, b in intervals:
        t = np.linspace(a, b, _FINE_GRID)
        s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(t), np.diff(h(t))))))
        pieces.append((t, s))
    counts = _allocate([float(s[-1]) for _, s in pieces], n)
    out = []
    for idx, ((t, s), k) in enumerate(zip(pieces, counts, strict=True)):
        if k == 0:
            continue
        if idx == 0:
            target = np.linspace(0.0, s[-1], k) if k > 1 else np.array([s[-1]])
        else:
            target = s[-1] * np.linspace(_OPEN_START, 1.0, k)
        tt = np.interp(target, s, t)
        out.append(np.column_stack([tt, h(tt)]))
    return np.concatenate(out, axis=0)


def _simplex_points(n_obj: int, n: int) -> FloatArray:
    """The largest Das-Dennis lattice on the unit simplex with at most ``n`` points.

    Shape ``(N, n_obj)`` with ``N <= n``; rows are non-negative and sum to 1. Uses pymoo's
    ``get_reference_directions("das-dennis", ...)``, which is computed, not downloaded.
    """
    partitions = 0
    while math.comb(partitions + n_obj, n_obj - 1) <= n:
        partitions += 1
    dirs = get_reference_directions("das-dennis", n_obj, n_partitions=partitions)
    return np.asarray(dirs, dtype=float)


def _check_ref_dirs(ref_dirs: Any, n_obj: int) -> FloatArray:
    w = np.asarray(ref_dirs, dtype=float)
    if w.ndim != 2 or w.shape[1] != n_obj or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(
            f"option 'ref_dirs' must be a finite non-negative array of shape (N, {n_obj}), "
            f"got shape {w.shape}"
        )
    if np.any(w.sum(axis=1) <= 0):
        raise ValueError("option 'ref_dirs' must not contain an all-zero direction")
    return w


def _zdt3_f2(f1: FloatArray) -> FloatArray:
    return 1.0 - np.sqrt(f1) - f1 * np.sin(10.0 * np.pi * f1)


@lru_cache(maxsize=1)
def _zdt3_intervals() -> tuple[tuple[float, float], ...]:
    return tuple(_nondominated_intervals(_zdt3_f2, 0.0, 1.0))


@lru_cache(maxsize=1)
def _zdt6_f1_min() -> float:
    """Smallest value of ZDT6's ``f1(x) = 1 - exp(-4x) sin(6 pi x)**6`` on ``[0, 1]``.

    ``exp(-4x) sin(6 pi x)**6`` is largest on its first hump, where the derivative
    ``exp(-4x) sin**5 (36 pi cos - 4 sin)`` vanishes: ``tan(6 pi x) = 9 pi``.
    """
    x = math.atan(9.0 * math.pi) / (6.0 * math.pi)
    return 1.0 - math.exp(-4.0 * x) * math.sin(6.0 * math.pi * x) ** 6


def _integer_root(n: int, d: int) -> int:
    """The largest integer ``r >= 1`` with ``r**d <= n`` (1 if ``n < 1``)."""
    r = max(1, round(n ** (1.0 / d)))
    while r > 1 and r**d > n:
        r -= 1
    while (r + 1) ** d <= n:
        r += 1
    return r


def _dtlz7_gain(f: FloatArray) -> FloatArray:
    """``f (1 + sin(3 pi f))``: what one of DTLZ7's first ``M-1`` objectives buys for ``f_M``."""
    return f * (1.0 + np.sin(3.0 * np.pi * f))


@lru_cache(maxsize=1)
def _dtlz7_intervals() -> tuple[tuple[float, float], ...]:
    """Values of ``f_i`` (``i < M``) that occur on DTLZ7's front, as intervals of ``[0, 1]``.

    ``f_M`` falls as ``sum_i gain(f_i)`` grows, so a point is optimal iff every ``f_i`` is
    optimal for the one-dimensional trade-off (minimise ``f_i``, maximise ``gain(f_i)``).
    """
    return tuple(_nondominated_intervals(lambda f: -_dtlz7_gain(f), 0.0, 1.0))


def _dtlz7_coordinates(k: int) -> FloatArray:
    """``k`` values spread over DTLZ7's optimal ``f_i`` intervals, by length.

    Every interval but the first starts a hair (``_OPEN_START`` of its length) after its
    start: there ``gain`` only equals the previous interval's maximum, so the start itself
    is weakly dominated.
    """
    intervals = _dtlz7_intervals()
    counts = _allocate([b - a for a, b in intervals], k)
    values = []
    for idx, ((a, b), c) in enumerate(zip(intervals, counts, strict=True)):
        if c == 0:
            continue
        if idx == 0:
            values.append(np.linspace(a, b, c) if c > 1 else np.array([b]))
        else:
            values.append(a + (b - a) * np.linspace(_OPEN_START, 1.0, c))
    return np.concatenate(values)


def _dtlz7_random_coordinates(n: int, dims: int) -> FloatArray:
    """``(n, dims)`` values drawn uniformly (fixed seed) from DTLZ7's optimal intervals."""
    intervals = _dtlz7_intervals()
    lengths = np.array([b - a for a, b in intervals])
    u = np.random.default_rng(_DTLZ7_SEED).uniform(0.0, lengths.sum(), size=(n, dims))
    out = np.empty_like(u)
    offset = 0.0
    for (a, _b), length in zip(intervals, lengths, strict=True):
        inside = (u >= offset) & (u <= offset + length)
        out[inside] = a + (u[inside] - offset)
        offset += length
    return out


# --------------------------------------------------------------------------------------------
# problems


def _cache_key(args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    key = (args, tuple(sorted(kwargs.items())))
    try:
        hash(key)
    except TypeError:
        return None
    return key


class _LocalFront:
    """Mixin for pymoo problems whose Pareto front is computed here.

    ``pareto_front`` returns an ``(N, n_obj)`` float array (sorted by ``f1`` for two
    objectives, as pymoo does) and caches it per argument set; each call returns a copy.
    """

    n_obj: int

    def pareto_front(
        self, *args: Any, use_cache: bool = True, set_cache: bool = True, **kwargs: Any
    ) -> FloatArray:
        key = _cache_key(args, kwargs)
        cache: dict[Any, FloatArray] = self.__dict__.setdefault("_front_cache", {})
        if use_cache and key is not None and key in cache:
            return cache[key].copy()
        front = np.atleast_2d(np.asarray(self._calc_pareto_front(*args, **kwargs), dtype=float))
        if front.shape[1] == 2:
            front = front[np.argsort(front[:, 0], kind="stable")]
        if set_cache and key is not None:
            cache[key] = front
        return front.copy()

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        raise NotImplementedError


class ZDT1(_LocalFront, _zdt.ZDT1):
    """pymoo's ZDT1 (``n_var`` in ``[0, 1]``, 2 objectives); front ``f2 = 1 - sqrt(f1)``."""

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        n = _front_size(n_pareto_points, 2)
        return _sample_curve(lambda f1: 1.0 - np.sqrt(f1), [(0.0, 1.0)], n)


class ZDT2(_LocalFront, _zdt.ZDT2):
    """pymoo's ZDT2 (``n_var`` in ``[0, 1]``, 2 objectives); front ``f2 = 1 - f1**2``."""

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        n = _front_size(n_pareto_points, 2)
        return _sample_curve(lambda f1: 1.0 - f1**2, [(0.0, 1.0)], n)


class ZDT3(_LocalFront, _zdt.ZDT3):
    """pymoo's ZDT3 (``n_var`` in ``[0, 1]``, 2 objectives); front: the five non-dominated
    pieces of ``f2 = 1 - sqrt(f1) - f1 sin(10 pi f1)``."""

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        n = _front_size(n_pareto_points, 2)
        return _sample_curve(_zdt3_f2, _zdt3_intervals(), n)


class ZDT4(_LocalFront, _zdt.ZDT4):
    """pymoo's ZDT4 (``x1`` in ``[0, 1]``, the rest in ``[-5, 5]``); front as ZDT1."""

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        n = _front_size(n_pareto_points, 2)
        return _sample_curve(lambda f1: 1.0 - np.sqrt(f1), [(0.0, 1.0)], n)


class ZDT6(_LocalFront, _zdt.ZDT6):
    """pymoo's ZDT6 (``n_var`` in ``[0, 1]``); front ``f2 = 1 - f1**2``, ``f1 >= 0.28077...``."""

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        n = _front_size(n_pareto_points, 2)
        return _sample_curve(lambda f1: 1.0 - f1**2, [(_zdt6_f1_min(), 1.0)], n)


class _SimplexFront(_LocalFront):
    """Fronts that are a scaled image of the unit simplex (DTLZ1-4).

    ``pareto_front(n_pareto_points=n)`` uses the largest Das-Dennis lattice with at most
    ``n`` points; ``pareto_front(ref_dirs=W)`` maps given non-negative directions instead.
    """

    def _project(self, w: FloatArray) -> FloatArray:
        raise NotImplementedError

    def _calc_pareto_front(
        self, n_pareto_points: int | None = None, *, ref_dirs: Any = None
    ) -> FloatArray:
        if ref_dirs is not None:
            w = _check_ref_dirs(ref_dirs, self.n_obj)
        else:
            w = _simplex_points(self.n_obj, _front_size(n_pareto_points, self.n_obj))
        return self._project(w)


class _SphereFront(_SimplexFront):
    def _project(self, w: FloatArray) -> FloatArray:
        return w / np.linalg.norm(w, axis=1, keepdims=True)


class DTLZ1(_SimplexFront, _dtlz.DTLZ1):
    """pymoo's DTLZ1; front: the simplex ``sum(f) = 0.5``, ``f >= 0``."""

    def _project(self, w: FloatArray) -> FloatArray:
        return 0.5 * w / w.sum(axis=1, keepdims=True)


class DTLZ2(_SphereFront, _dtlz.DTLZ2):
    """pymoo's DTLZ2; front: the unit sphere ``|f| = 1``, ``f >= 0``."""


class DTLZ3(_SphereFront, _dtlz.DTLZ3):
    """pymoo's DTLZ3; front: the unit sphere ``|f| = 1``, ``f >= 0``."""


class DTLZ4(_SphereFront, _dtlz.DTLZ4):
    """pymoo's DTLZ4 (``alpha = 100``); front: the unit sphere ``|f| = 1``, ``f >= 0``."""


class _DegenerateCurveFront(_LocalFront):
    """DTLZ5/DTLZ6: the quarter great circle reached with the distance variables optimal.

    There all transformed angles but the first equal ``pi/4``, so with ``c = cos(pi/4)``
    ``f_1 = c**(M-2) cos(phi)``, ``f_i = c**(M-i) cos(phi)`` for ``2 <= i <= M-1`` and
    ``f_M = sin(phi)``, ``phi`` in ``[0, pi/2]``. Points are equally spaced in ``phi``,
    hence in arc length.
    """

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        m = self.n_obj
        n = _front_size(n_pareto_points, m)
        phi = np.linspace(0.0, np.pi / 2.0, n) if n > 1 else np.array([np.pi / 4.0])
        c = math.sqrt(0.5)
        scale = np.array([c ** (m - 2)] + [c ** (m - i) for i in range(2, m)])
        return np.column_stack([np.cos(phi)[:, None] * scale, np.sin(phi)])


class DTLZ5(_DegenerateCurveFront, _dtlz.DTLZ5):
    """pymoo's DTLZ5; front: a degenerate curve (see ``_DegenerateCurveFront``)."""


class DTLZ6(_DegenerateCurveFront, _dtlz.DTLZ6):
    """pymoo's DTLZ6; front: the same degenerate curve as DTLZ5."""


class DTLZ7(_LocalFront, _dtlz.DTLZ7):
    """pymoo's DTLZ7; front: ``2**(M-1)`` disconnected pieces.

    ``f_1..f_{M-1}`` take values in DTLZ7's optimal intervals (about ``[0, 0.2514]`` and
    ``[0.6316, 0.8594]``) on a regular grid, or, when a grid with at most
    ``n_pareto_points`` points would have fewer than 5 values per axis, as a fixed-seed
    uniform sample; ``f_M = (1 + g)(M - sum_i f_i/(1 + g)(1 + sin(3 pi f_i)))`` with the
    optimal ``g = 1``. Only mutually non-dominated points are kept.
    """

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        m = self.n_obj
        n = _front_size(n_pareto_points, m)
        per_axis = _integer_root(n, m - 1)
        if per_axis >= 5 or m == 2:
            axis = _dtlz7_coordinates(max(per_axis, 1))
            grids = np.meshgrid(*([axis] * (m - 1)), indexing="ij")
            head = np.column_stack([g.ravel() for g in grids])
        else:
            head = _dtlz7_random_coordinates(n, m - 1)
        g_opt = 1.0  # g = 1 + 9/k sum(x_M) is smallest, 1, at x_M = 0
        h = m - np.sum(head / (1.0 + g_opt) * (1.0 + np.sin(3.0 * np.pi * head)), axis=1)
        last = (1.0 + g_opt) * h
        front = np.column_stack([head, last])
        return front[moocore.is_nondominated(front)]
