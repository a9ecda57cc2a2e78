"""Figures of objective values and indicators: functions of data that return a matplotlib
``Figure``, never touching pyplot's global state (a notebook shows and restyles what they
return; :func:`benchmark.figures.output.save_figure` writes one).

* :func:`fronts_figure`: feasible fronts of every algorithm, 3-D scatter plus the pairwise
  projections (the paper's Fig. 7 is f2 vs f3). Axis ranges are robust to a few extreme
  points, which are drawn on the border and counted (:func:`front_range`).
* :func:`anytime_figure`: hypervolume (normalised as in the report) against evaluations,
  median and IQR band per algorithm; :func:`min_objectives_figure`: the minimum of each
  objective in the archive against evaluations (the paper's Fig. 6).
* :func:`boxes_figure`: each indicator over seeds (undefined runs counted under the names).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .. import indicators, plugins
from ..indicators import REF_POINT
from ..store import StoredRun


def objective_labels(run: StoredRun, m: int) -> list[str]:
    """``m`` axis labels of the run's problem: its objectives as recorded with the run (or,
    for older records, as registered), else ``f1 .. fm``."""
    declared = (run.config.problem.facts or {}).get("objectives")
    if declared is None:
        try:
            declared = plugins.resolve("problems", run.config.problem.name).objectives
        except ValueError:  # a plug-in that is not installed here: plain labels
            declared = ()
    return list(declared[:m]) if len(declared) >= m else [f"f{i + 1}" for i in range(m)]


#: Percentiles (over the union of the fronts drawn) that bound each objective's core range.
FRONT_CORE_PERCENTILES = (5.0, 95.0)
#: How far beyond the core the axis may reach to show a front whole, in core widths.
FRONT_REACH = 1.0
#: Blank band on either side of the shown data, as a fraction of its span; points beyond the
#: range are drawn in the middle of this band.
FRONT_PAD = 0.06


@dataclass(frozen=True)
class FrontRange:
    """The objective ranges a front figure shows: ``data`` (m, 2) is the window of values
    drawn where they are, ``axis`` (m, 2) the axis limits (``data`` plus a blank band), both
    in the objectives' units."""

    data: np.ndarray
    axis: np.ndarray

    def clip(self, f: np.ndarray, dims: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Points ``f`` (n, m) restricted to the objectives ``dims``: (their coordinates
        (n, len(dims)) with every value beyond the range moved into the blank band at that
        border, a mask (n,) of the points that were moved)."""
        cols = np.asarray(f, dtype=float)[:, list(dims)]
        lo, hi = self.data[list(dims), 0], self.data[list(dims), 1]
        band_lo = (self.axis[list(dims), 0] + lo) / 2
        band_hi = (self.axis[list(dims), 1] + hi) / 2
        below, above = cols < lo, cols > hi
        moved = np.where(below, band_lo, np.where(above, band_hi, cols))
        return moved, np.asarray((below | above).any(axis=1))


def front_range(
    points: np.ndarray,
    core: tuple[float, float] = FRONT_CORE_PERCENTILES,
    reach: float = FRONT_REACH,
    pad: float = FRONT_PAD,
) -> FrontRange:
    """The ranges to show for the union ``points`` (n, m) of every front in a figure.

    Per objective: the core is the ``core`` percentiles (5th–95th); the window spans the
    values that lie at most ``reach`` core widths beyond the core, so a front without
    outliers is shown whole and a handful of extreme points (a feasible but violently jerky
    motion, a penalty value) cannot squeeze the rest into a corner. With a
    core of zero width the window is the data's whole range. The axis adds ``pad`` of the
    window on either side. Non-finite values are ignored.
    """
    pts = np.asarray(points, dtype=float)
    m = pts.shape[1]
    data = np.zeros((m, 2))
    for i in range(m):
        v = pts[:, i][np.isfinite(pts[:, i])]
        if not len(v):
            data[i] = (0.0, 1.0)
            continue
        q_lo, q_hi = np.percentile(v, core)
        width = q_hi - q_lo
        if width > 0:  # the extreme values within reach (the core's ends are data too)
            kept = v[(v >= q_lo - reach * width) & (v <= q_hi + reach * width)]
            data[i] = (kept.min(), kept.max())
        else:
            data[i] = (v.min(), v.max())
    span = data[:, 1] - data[:, 0]
    # a single value still gets a visible axis, scaled to its magnitude
    margin = np.where(span > 0, pad * span, pad * np.maximum(np.abs(data[:, 0]), 1.0))
    return FrontRange(data, np.column_stack([data[:, 0] - margin, data[:, 1] + margin]))


def _beyond_note(
    points: np.ndarray, window: FrontRange, dims: Sequence[int], labels: Sequence[str]
) -> str:
    """The note "k points beyond the range (× on the border): f2 up to 2.06" of the panel of
    objectives ``dims``, for the union ``points`` (n, m) of the fronts drawn ("" if none)."""
    _, moved = window.clip(points, dims)
    if not moved.any():
        return ""
    extremes = []
    for d in dims:
        v = points[:, d]
        lo, hi = window.data[d]
        parts = [f"down to {v.min():.4g}"] if (v < lo).any() else []
        parts += [f"up to {v.max():.4g}"] if (v > hi).any() else []
        if parts:
            extremes.append(f"{labels[d].split(':')[0]} " + ", ".join(parts))
    count = int(moved.sum())
    plural = "s" if count != 1 else ""
    return f"{count} point{plural} beyond the range (× on the border): " + "; ".join(extremes)


def fronts_figure(
    fronts: Mapping[str, Sequence[np.ndarray]], labels: Sequence[str], title: str = ""
) -> Figure:
    """Fronts per algorithm: ``fronts[alg]`` is a list of (n, m) objective arrays (one per
    run), in the objectives' units, which ``labels`` (m) name. A 3-D scatter for three
    objectives plus every pairwise projection (the paper's Fig. 7 is f2 against f3).

    Every panel shows the same range per objective, from the union of all the fronts
    (:func:`front_range`): the 5th–95th percentile core, widened up to one core width on
    either side to keep whole fronts in view. Percentiles rather than the extremes because one
    extreme point would otherwise set the scale and flatten every other front (in an
    11-algorithm run of the paper problem, one f2 of 2.06 rad/s³ against 0.003–0.011 for
    the other 76 points); 5–95 rather than 1–99 because the fronts drawn hold tens of points
    and, at that size, the 99th percentile interpolates into the outlier itself (0.5 there). Points beyond the range are drawn as small × in the band at the border they
    exceed, and each panel states how many there are and how far they reach, so nothing is
    hidden. Linear axes, not logarithmic: objectives can be zero or negative (f1 includes
    the clearance bonus), and the front's shape is compared on linear axes (the paper's
    Fig. 7)."""
    m = next((len(f[0]) for fs in fronts.values() for f in fs if len(f)), len(labels))
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    ncols = len(pairs) + (1 if m == 3 else 0)
    fig = Figure(figsize=(5.2 * ncols, 4.4))
    colors = mpl.rcParams["axes.prop_cycle"].by_key()["color"]
    ax3 = fig.add_subplot(1, ncols, 1, projection="3d") if m == 3 else None
    first = 2 if m == 3 else 1
    axes = [fig.add_subplot(1, ncols, first + k) for k in range(len(pairs))]
    drawn = [np.asarray(f, dtype=float) for fs in fronts.values() for f in fs if len(f)]
    union = np.vstack(drawn) if drawn else np.zeros((0, m))
    window = front_range(union)
    panels: list[tuple[Any, tuple[int, ...]]] = list(zip(axes, pairs, strict=True))
    if ax3 is not None:
        panels.append((ax3, (0, 1, 2)))
    for n, (alg, arrays) in enumerate(sorted(fronts.items())):
        for k, f in enumerate(arrays):
            if not len(f):
                continue
            f = np.asarray(f, dtype=float)
            kw = {
                "s": 10,
                "color": colors[n % len(colors)],
                "alpha": 0.8 if len(arrays) == 1 else 0.35,
                "label": alg if k == 0 else None,
            }
            for ax, dims in panels:
                coords, moved = window.clip(f, dims)
                ax.scatter(*coords[~moved].T, **kw)
                if moved.any():
                    ax.scatter(*coords[moved].T, marker="x", s=14, lw=0.8, color=kw["color"])
    for ax, (i, j) in zip(axes, pairs, strict=True):
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
    if ax3 is not None:
        ax3.set_xlabel(labels[0], fontsize=7)
        ax3.set_ylabel(labels[1], fontsize=7)
        ax3.set_zlabel(labels[2], fontsize=7)
    for ax, dims in panels:
        set_zlim: Any = getattr(ax, "set_zlim", None)  # a 3-D panel's only
        setters = [s for s in (ax.set_xlim, ax.set_ylim, set_zlim) if s is not None]
        for setter, d in zip(setters, dims, strict=False):
            setter(*window.axis[d])
        note = _beyond_note(union, window, dims, labels)
        if note:
            place = ax.text if ax3 is None or ax is not ax3 else ax3.text2D
            # above the panel, where it cannot hide a point
            place(0.0, 1.01, note, transform=ax.transAxes, fontsize=7, va="bottom")
    if axes:
        axes[-1].legend(fontsize=8, loc="best")
    fig.subplots_adjust(wspace=0.4)
    fig.suptitle(title or "feasible non-dominated fronts")
    return fig


def anytime_figure(frame: pd.DataFrame, title: str = "") -> Figure:
    """Normalised hypervolume against evaluations: median and IQR band per algorithm, from
    an :func:`anytime_frames` table of one problem."""
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.add_subplot()
    for alg, block in frame.groupby("algorithm"):
        q = block.groupby("n_eval")["hv"].quantile([0.25, 0.5, 0.75]).unstack()
        ax.plot(q.index, q[0.5], label=str(alg))
        ax.fill_between(q.index, q[0.25], q[0.75], alpha=0.2)
    ax.set_xscale("log")
    ax.set_xlabel("function evaluations")
    ax.set_ylabel(f"hypervolume (normalised, ref {REF_POINT})")
    ax.set_title(title or "median and IQR over seeds")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def min_objectives_figure(frame: pd.DataFrame, labels: Sequence[str], title: str = "") -> Figure:
    """The minimum of each objective in the archive against evaluations, median over seeds
    (the paper's Fig. 6), from an :func:`anytime_frames` table of one problem."""
    mins = [c for c in frame.columns if c.startswith("min_")]
    fig = Figure(figsize=(4.6 * len(mins), 3.8))
    axes = np.atleast_1d(fig.subplots(1, len(mins)))
    for ax, col, name in zip(axes, mins, labels, strict=False):
        for alg, block in frame.groupby("algorithm"):
            med = block.groupby("n_eval")[col].median()
            ax.plot(med.index, med.values, label=str(alg))
        ax.set_xscale("log")
        ax.set_xlabel("function evaluations")
        ax.set_ylabel(f"minimum {name}")
        ax.grid(alpha=0.3)
    if axes[-1].get_legend_handles_labels()[0]:
        axes[-1].legend(fontsize=8)
    fig.suptitle(title or "minimum objective values in the archive (median over seeds)")
    return fig


def boxes_figure(tidy: pd.DataFrame, problem: str) -> Figure:
    """Each registered indicator over seeds per algorithm for one problem label of a tidy
    table. Runs whose value is undefined or infinite cannot be drawn: their count is shown
    under the algorithm's name, so a failing algorithm never looks better than it is."""
    block = tidy[tidy.problem == problem]
    inds = [n for n in indicators.names() if n in set(block.indicator)]
    fig = Figure(figsize=(4.2 * len(inds), 3.8))
    axes = np.atleast_1d(fig.subplots(1, len(inds)))
    for ax, ind in zip(axes, inds, strict=True):
        sub = block[block.indicator == ind]
        algs = sorted(sub.algorithm.unique())
        values = [sub[sub.algorithm == a]["value"].to_numpy(dtype=float) for a in algs]
        data = [v[np.isfinite(v)] for v in values]
        ticks = [
            a if np.isfinite(v).all() else f"{a}\n({int((~np.isfinite(v)).sum())} undefined)"
            for a, v in zip(algs, values, strict=True)
        ]
        ax.boxplot(data, tick_labels=ticks)
        entry = indicators.describe(ind)
        note = "" if entry.pareto_compliant else " (not Pareto compliant)"
        arrow = "↑" if entry.higher_is_better else "↓"
        ax.set_title(f"{ind} {arrow}{note}", fontsize=9)
        ax.tick_params(axis="x", rotation=45, labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{problem}: indicators over seeds")
    return fig
