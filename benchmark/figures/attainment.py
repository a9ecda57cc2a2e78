"""Figures of empirical attainment functions: functions of data that return a ``Figure``.

Drawn the usual way (the R ``eaf`` package's ``eafplot`` / ``eafdiffplot``), from the arrays
of :mod:`benchmark.analysis.attainment`, in raw objective units, never touching pyplot's
global state. :class:`benchmark.results.Results` composes them per problem, and ``bench plot``
saves them as ``eaf_<problem>`` and ``eafdiff_<problem>_<a>_vs_<b>``:

* :func:`attainment_figure`: per algorithm, the best, median and worst attainment surfaces as
  staircases (one row per pair of objectives);
* :func:`eafdiff_figure`: two panels per pair of objectives, where A attains more often than B
  (left) and where B attains more often than A (right), shaded by the difference in the share
  of runs with a colour bar, the grand-best and grand-worst surfaces of all runs of both in
  each panel and each algorithm's median surface (dashed) in its own panel.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PolyCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from ..analysis.attainment import AttainmentSurface, EAFDifference, Pair

#: line style of each named surface (other names are drawn dash-dotted)
LEVEL_STYLES: Mapping[str, str] = {"best": "--", "median": "-", "worst": ":"}

#: above this many rectangles in a panel the shading is stored as an image in vector formats
RASTERIZE_ABOVE = 2000

#: (lower, upper), each (m,): axis limits in raw objective units
BoundsLike = tuple[Sequence[float] | np.ndarray, Sequence[float] | np.ndarray]


def staircase(points: np.ndarray, upper: Sequence[float] | np.ndarray) -> np.ndarray:
    """The vertices (2k + 1, 2) of the boundary of the region that a surface's ``points``
    (k, 2) attain (minimisation), closed at ``upper`` (2,): down from (x_1, upper_y) to the
    point of smallest x_1, right to the next point's x, down to it, ..., right from the last
    point to upper_x. (0, 2) for no point."""
    if not len(points):
        return np.empty((0, 2))
    p = np.asarray(points, dtype=float)
    p = p[np.argsort(p[:, 0], kind="stable")]
    verts = np.empty((2 * len(p) + 1, 2))
    verts[0] = p[0, 0], upper[1]
    verts[1::2] = p
    verts[2::2, 0] = np.append(p[1:, 0], upper[0])
    verts[2::2, 1] = p[:, 1]
    return verts


def attainment_figure(
    surfaces: Mapping[str, Mapping[Pair, Mapping[str, AttainmentSurface]]],
    labels: Sequence[str],
    title: str = "",
    *,
    bounds: BoundsLike | None = None,
    overlay: bool = False,
) -> Figure:
    """Attainment surfaces as staircases: ``surfaces[alg][(i, j)][name]`` (from
    :func:`~benchmark.analysis.attainment.pairwise_surfaces`), one row per objective pair and
    one column per algorithm (black, a line style per level), or every algorithm in one
    column (``overlay``: a colour per algorithm). ``labels`` names the objectives (with
    units); ``bounds`` are the axis limits (default: the surfaces' range plus 5%), and the
    staircases are closed at the upper one. A surface no point reaches (e.g. the worst one
    when a run found nothing feasible) is named "none" in the legend."""
    algs = sorted(surfaces)
    if not algs:
        raise ValueError("no algorithm to draw")
    pairs = sorted({pair for alg in algs for pair in surfaces[alg]})
    ncols = 1 if overlay else len(algs)
    fig = Figure(figsize=(4.6 * ncols + 0.6, 4.0 * len(pairs)), layout="constrained")
    axes = fig.subplots(len(pairs), ncols, squeeze=False)
    colors = mpl.rcParams["axes.prop_cycle"].by_key()["color"]
    for row, pair in enumerate(pairs):
        drawn = [s.points for alg in algs for s in surfaces[alg].get(pair, {}).values()]
        lo, hi = _pair_bounds(bounds, pair, drawn)
        for n, alg in enumerate(algs):
            ax = axes[row, 0 if overlay else n]
            for name, surface in surfaces[alg].get(pair, {}).items():
                text = f"{name} ({surface.level}/{surface.n_runs} runs)"
                _line(
                    ax,
                    staircase(surface.points, hi),
                    f"{alg}: {text}" if overlay else text,
                    color=colors[n % len(colors)] if overlay else "k",
                    ls=LEVEL_STYLES.get(name, "-."),
                )
            if not overlay:
                ax.set_title(alg, fontsize=10)
        for ax in axes[row]:
            _frame(ax, labels, pair, lo, hi)
    fig.suptitle(title or "attainment surfaces over runs")
    return fig


def eafdiff_figure(
    diffs: Mapping[Pair, EAFDifference],
    labels: Sequence[str],
    names: tuple[str, str],
    title: str = "",
    *,
    bounds: BoundsLike | None = None,
    cmap: str = "Greys",
) -> Figure:
    """The EAF differences of algorithms A and B (``names``), ``diffs[(i, j)]`` from
    :func:`~benchmark.analysis.attainment.pairwise_differences`: per objective pair a row of
    two panels, left where A attains more often than B, right where B attains more often than
    A, shaded by the difference in the share of runs attaining (0..1, colour bar); in both the
    grand-best and grand-worst attainment surfaces of all runs of A and B (solid black), in
    each the median surface of its algorithm (dashed red). ``labels`` names the objectives
    (with units); ``bounds`` are the axis limits (default: the range of the rectangles'
    corners and the surfaces plus 5%), and open rectangles and staircases are closed at the
    upper one."""
    pairs = sorted(diffs)
    if not pairs:
        raise ValueError("no EAF difference to draw")
    a, b = names
    fig = Figure(figsize=(11.0, 4.2 * len(pairs)), layout="constrained")
    axes = fig.subplots(len(pairs), 2, squeeze=False)
    norm = Normalize(0.0, 1.0)
    colormap = mpl.colormaps[cmap]
    for row, pair in enumerate(pairs):
        d = diffs[pair]
        drawn = [d.grand_best, d.grand_worst, d.median_a, d.median_b, d.lower, d.upper]
        lo, hi = _pair_bounds(bounds, pair, drawn)
        lower, upper = d.clipped(hi)
        sides = (
            (axes[row, 0], d.a_better, d.median_a, (a, b, d.n_a)),
            (axes[row, 1], d.b_better, d.median_b, (b, a, d.n_b)),
        )
        for ax, mask, median, (better, worse, n) in sides:
            if mask.any():
                lx, ly, ux, uy = lower[mask, 0], lower[mask, 1], upper[mask, 0], upper[mask, 1]
                corners = np.stack([[lx, ly], [ux, ly], [ux, uy], [lx, uy]]).transpose(2, 0, 1)
                ax.add_collection(
                    PolyCollection(
                        list(corners),
                        array=np.abs(d.diff[mask]),
                        cmap=colormap,
                        norm=norm,
                        # edges in the face colour close the hairline gaps between tiles
                        edgecolors="face",
                        linewidths=0.3,
                        # tens of thousands of tiles (fronts of ~1000 points) would make the
                        # PDF heavy and slow to view; the lines stay vectors
                        rasterized=bool(mask.sum() > RASTERIZE_ABOVE),
                    )
                )
            else:
                ax.text(
                    0.5,
                    0.5,
                    "nowhere",
                    transform=ax.transAxes,
                    ha="center",
                    color="0.3",
                    bbox={"fc": "white", "ec": "0.7"},
                )
            _line(ax, staircase(d.grand_best, hi), "grand best", color="k", ls="-")
            _line(ax, staircase(d.grand_worst, hi), "grand worst", color="k", ls="-", lw=0.9)
            _line(ax, staircase(median, hi), f"{better} median", color="tab:red", ls="--")
            ax.set_title(f"{better} attains more often than {worse} ({n} runs)", fontsize=9)
            _frame(ax, labels, pair, lo, hi)
        bar = fig.colorbar(
            mpl.cm.ScalarMappable(norm=norm, cmap=colormap), ax=list(axes[row]), shrink=0.9
        )
        bar.set_label("difference in the share of runs attaining", fontsize=8)
    fig.suptitle(title or f"EAF differences: {a} vs {b}")
    return fig


def _line(ax: Axes, verts: np.ndarray, label: str, *, color: str, ls: str, lw: float = 1.4) -> None:
    """A staircase, or only a legend entry saying that no point reaches this level."""
    if len(verts):
        ax.plot(verts[:, 0], verts[:, 1], label=label, color=color, ls=ls, lw=lw)
    else:
        ax.plot([], [], label=f"{label}: none", color=color, ls=ls, lw=lw)


def _frame(ax: Axes, labels: Sequence[str], pair: Pair, lo: np.ndarray, hi: np.ndarray) -> None:
    i, j = pair
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_xlabel(labels[i] if i < len(labels) else f"f{i + 1}")
    ax.set_ylabel(labels[j] if j < len(labels) else f"f{j + 1}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")


def _pair_bounds(
    bounds: BoundsLike | None, pair: Pair, arrays: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (2,), of objectives ``pair``: the given ``bounds``, else the
    range of the finite coordinates of ``arrays`` (each (k, 2)) widened by 5% a side."""
    if bounds is not None:
        lower, upper = (np.atleast_1d(np.asarray(v, dtype=float)) for v in bounds)
        if (
            min(len(lower), len(upper)) <= max(pair)
            or not (lower[list(pair)] < upper[list(pair)]).all()
        ):
            raise ValueError(
                f"bounds={bounds!r}: use (lower, upper), one value per objective, lower < upper"
            )
        return lower[list(pair)], upper[list(pair)]
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for arr in arrays:
        for k in range(2):
            col = arr[:, k][np.isfinite(arr[:, k])] if len(arr) else arr[:0, 0]
            if len(col):
                lo[k], hi[k] = min(lo[k], col.min()), max(hi[k], col.max())
    lo, hi = np.where(np.isfinite(lo), lo, 0.0), np.where(np.isfinite(hi), hi, 1.0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return lo - 0.05 * span, hi + 0.05 * span
