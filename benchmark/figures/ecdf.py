"""Experiment-level figures of runtimes: the runtime ECDFs and the feasibility curves of every
algorithm, one panel per group (docs/runtimes.md). Functions of the tables of
:mod:`benchmark.analysis.aggregates` that return a matplotlib ``Figure``, never touching
pyplot's global state (saving: :func:`benchmark.figures.output.save_figure`)."""

from __future__ import annotations

import math

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .table import NotDrawn

__all__ = ["ecdf_figure", "feasibility_figure"]

#: panels per row of a grouped figure
COLUMNS = 3


def _panels(frame: pd.DataFrame, by: str | None) -> list[tuple[str, pd.DataFrame]]:
    if by is None:
        return [("all problems", frame)]
    return [(f"{by} = {key or '(none)'}", block) for key, block in frame.groupby(by, sort=True)]


def _grid(n: int) -> tuple[Figure, list[Axes]]:
    cols = min(COLUMNS, n)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.6 * cols, 3.6 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, list(axes[:n])


def _colours(algorithms: list[str]) -> dict[str, object]:
    cycle = mpl.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
    return {a: cycle[i % len(cycle)] for i, a in enumerate(algorithms)}


def _steps(
    ax: Axes, frame: pd.DataFrame, colours: dict[str, object], start: float, end: float, name: str
) -> None:
    """One step line per algorithm from (``start``, 0) to ``end`` at its last level."""
    for alg, block in frame.groupby("algorithm", sort=True):
        xs = block["x"].to_numpy(dtype=float)
        ys = block["fraction"].to_numpy(dtype=float)
        keep = np.isfinite(xs)
        xs, ys = xs[keep], ys[keep]
        last = ys[-1] if len(ys) else 0.0
        x = np.concatenate([[start], xs, [max(end, xs[-1] if len(xs) else end)]])
        y = np.concatenate([[0.0], ys, [last]])
        ax.step(x, y, where="post", color=colours[str(alg)], label=f"{alg} ({name} {last:.2f})")


def ecdf_figure(
    table: pd.DataFrame,
    *,
    by: str | None = None,
    axis: str = "evaluations",
    budget: float | None = None,
    title: str = "",
    start: float | None = None,
) -> Figure:
    """The runtime ECDFs of :func:`~benchmark.analysis.aggregates.ecdf_table`: per group
    ``by`` one panel, per algorithm one step line (log x axis; evaluations start at
    ``start``, the first generation, where the area under the ECDF starts (1 when not
    given), and end at ``budget``, marked by a dotted line); the legend gives each final
    fraction."""
    finite = table["x"][np.isfinite(table["x"])]
    if axis == "seconds" and not len(finite):
        raise NotDrawn("no run recorded its seconds (runs stored before the archive log)")
    if not len(table):
        raise NotDrawn("no runtimes to draw")
    panels = _panels(table, by)
    fig, axes = _grid(len(panels))
    colours = _colours(sorted({str(a) for a in table["algorithm"]}))
    if axis == "evaluations":
        start = max(1.0, float(start)) if start else 1.0
        end = float(budget) if budget else float(finite.max()) if len(finite) else 10.0
        xlabel = "function evaluations"
    else:
        positive = finite[finite > 0]
        start = float(positive.min()) / 2 if len(positive) else 1e-3
        end = float(positive.max()) * 1.2 if len(positive) else 1.0
        xlabel = "seconds since the optimiser started"
    for ax, (name, block) in zip(axes, panels, strict=True):
        _steps(ax, block, colours, start, end, "reached")
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("fraction of (instance, target, seed)")
        if axis == "evaluations" and budget:
            ax.axvline(float(budget), color="0.5", linestyle=":", linewidth=1)
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(title or "runtime ECDFs, COCO's 58 hypervolume-gap targets", fontsize=10)
    return fig


def feasibility_figure(
    table: pd.DataFrame, *, by: str | None = None, budget: float | None = None, title: str = ""
) -> Figure:
    """The feasibility curves of :func:`~benchmark.analysis.aggregates.feasibility_table`:
    the fraction of runs with a feasible point against evaluations (log axis), per group."""
    if not len(table):
        raise NotDrawn("no runs to draw")
    panels = _panels(table, by)
    fig, axes = _grid(len(panels))
    colours = _colours(sorted({str(a) for a in table["algorithm"]}))
    finite = table["x"][np.isfinite(table["x"])]
    end = float(budget) if budget else float(finite.max()) if len(finite) else 10.0
    for ax, (name, block) in zip(axes, panels, strict=True):
        _steps(ax, block, colours, 1.0, end, "feasible")
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("function evaluations")
        ax.set_ylabel("fraction of runs with a feasible point")
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(title or "runs with a feasible point by evaluation e", fontsize=10)
    return fig
