"""Figures of stored runs: functions of data that return a matplotlib ``Figure``.

They never touch pyplot's global state (a notebook shows and restyles what they return);
:func:`save_figure` writes one as PNG and PDF. :class:`benchmark.results.Results` composes
them per problem, and ``bench plot`` saves that set under ``<out>/<experiment>/plots/``:

* ``fronts_<problem>``: feasible fronts of every algorithm, 3-D scatter plus the pairwise
  projections (the paper's Fig. 7 is f2 vs f3); the best-median run by hypervolume or all runs.
  Axis ranges are robust to a few extreme points, which are drawn on the border and counted.
* ``anytime_<problem>``: hypervolume (normalised as in the report) against evaluations, median
  and IQR band per algorithm; ``minobj_<problem>``: the minimum of each objective in the
  archive against evaluations (the paper's Fig. 6).
* ``box_<problem>``: each indicator over seeds (undefined runs counted under the names).
* ``trajectory_<problem>_<algorithm>_<pick>`` (trajectory problems): for the knee (closest to
  the ideal point after normalisation), or the minimum of f2 or f3 (the paper's S2, S3) of the
  best-median run: joint angles, rates, end-effector position and orientation, clearance over
  time (Figs. 8, 10-12), and ``arm_...`` snapshots of the arm with the obstacle (Fig. 9) at
  true scale, its links between the collision nodes the clearance is computed from.
"""

from __future__ import annotations

import functools
import json
import threading
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import matplotlib as mpl
import matplotlib.image
import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, MultipleLocator
from matplotlib.transforms import Bbox

import problems
from problems.planning.problem import Simulation, TrajectoryProblem
from problems.planning.settings import PlanningSettings
from problems.robot.kinematics import forward_kinematics, node_positions
from problems.robot.model import RobotModel
from problems.robot.trig import sincos_for

from .. import atomic, indicators, plugins
from ..analysis.report import algorithm_label, problem_label
from ..indicators import REF_POINT, normalised_hypervolume, normalize
from ..store import StoredRun, as_tuples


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


#: Resolution of the saved PNG (dots per inch) and the border kept around the drawing (in).
PNG_DPI = 130
PAD_INCHES = 0.1


def save_figure(fig: Figure, folder: Path, stem: str) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.pdf`` in ``folder`` (atomically), both cropped
    to the drawing plus a 0.1 in border, and return the paths.

    ``savefig(bbox_inches="tight")`` lays the figure out twice per format (once to measure,
    once to draw), four passes per figure and most of ``bench plot``'s time. Here one Agg
    pass at the PNG's resolution both measures the tight box and is the PNG (cropped from its
    pixel buffer, the border outside the canvas filled with the figure's colour), and the PDF
    is drawn once with that box (measured with Agg's text metrics, which the 0.1 in border
    absorbs): two passes, the same pictures. Only a drawing that itself reaches past the
    canvas (e.g. rotated tick labels below it) costs a second PNG pass.
    """
    png, pdf = folder / f"{stem}.png", folder / f"{stem}.pdf"
    with atomic.atomic_path(png) as tmp_png, atomic.atomic_path(pdf) as tmp_pdf:
        _draw_cropped(fig, tmp_png, tmp_pdf)
    return [png, pdf]


def _draw_cropped(fig: Figure, png: Path, pdf: Path) -> None:
    """The two passes of :func:`save_figure`: ``png`` from Agg's buffer, ``pdf`` with its box."""
    saved_dpi = fig.dpi
    try:
        fig.dpi = PNG_DPI
        width, height = (int(v) for v in fig.bbox.size)  # as FigureCanvasAgg does
        renderer = RendererAgg(width, height, PNG_DPI)
        fig.draw(renderer)
        tight = fig.get_tightbbox(renderer)
        box = tight.padded(PAD_INCHES)
        w_in, h_in = fig.get_size_inches()
        if tight.x0 >= 0 and tight.y0 >= 0 and tight.x1 <= w_in and tight.y1 <= h_in:
            pixels = _crop(np.asarray(renderer.buffer_rgba()), box, fig.get_facecolor())
            matplotlib.image.imsave(png, pixels, format="png", dpi=PNG_DPI)
        else:  # part of the drawing lies off the canvas: let savefig enlarge it
            fig.savefig(png, dpi=PNG_DPI, bbox_inches=box)
    finally:
        fig.dpi = saved_dpi
    fig.savefig(pdf, dpi=PNG_DPI, bbox_inches=Bbox(box.get_points()))


def _crop(buffer: np.ndarray, box: Bbox, facecolor: Any) -> np.ndarray:
    """The pixels (rows, cols, 4) uint8 of ``box`` (in, origin bottom left) cut from the
    canvas ``buffer`` (rows from the top) at :data:`PNG_DPI`, with the size savefig gives a
    canvas of that box; what lies outside the canvas (border only) is ``facecolor``."""
    height, width = buffer.shape[:2]
    c0, r1 = round(box.x0 * PNG_DPI), height - round(box.y0 * PNG_DPI)
    c1, r0 = c0 + int(box.width * PNG_DPI), r1 - int(box.height * PNG_DPI)
    fill = np.round(np.asarray(mpl.colors.to_rgba(facecolor)) * 255).astype(np.uint8)
    out = np.empty((r1 - r0, c1 - c0, 4), dtype=np.uint8)
    out[:] = fill
    src_r, src_c = slice(max(r0, 0), min(r1, height)), slice(max(c0, 0), min(c1, width))
    dst_r = slice(src_r.start - r0, src_r.stop - r0)
    dst_c = slice(src_c.start - c0, src_c.stop - c0)
    out[dst_r, dst_c] = buffer[src_r, src_c]
    return out


def slug(text: str) -> str:
    """``text`` as a file-name stem (at most 80 characters)."""
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)[:80]


def best_median_runs(runs: list[StoredRun], tidy: pd.DataFrame, label: str) -> dict[str, StoredRun]:
    """Per algorithm, the run whose hv is the median (lower median for even counts)."""
    out = {}
    hv = tidy[(tidy.problem == label) & (tidy.indicator == "hv")]
    for alg, block in hv.groupby("algorithm"):
        ordered = block.sort_values(["value", "seed"])
        seed = int(ordered.iloc[(len(ordered) - 1) // 2]["seed"])
        for run in runs:
            if (
                problem_label(run) == label
                and algorithm_label(run) == alg
                and run.config.seed_index == seed
            ):
                out[str(alg)] = run
    return out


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
        setters = (ax.set_xlim, ax.set_ylim, getattr(ax, "set_zlim", None))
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


def anytime_frames(runs: list[StoredRun], ideal: np.ndarray, nadir: np.ndarray) -> pd.DataFrame:
    """One row per (run, checkpoint): algorithm, seed, n_eval, hv and the minimum of each
    objective in the archive (NaN while nothing is feasible)."""
    rows = []
    for run in runs:
        ck = run.checkpoints
        fcols = [c for c in ck.columns if c.startswith("f")]
        for (_, n_eval), block in ck.groupby(["checkpoint", "n_eval"], sort=True):
            f = block[fcols].to_numpy(dtype=float)
            f = f[~np.isnan(f).any(axis=1)]
            hv = normalised_hypervolume(normalize(f, ideal, nadir))
            mins = f.min(axis=0) if len(f) else np.full(len(fcols), np.nan)
            rows.append(
                {
                    "problem": problem_label(run),
                    "algorithm": algorithm_label(run),
                    "seed": run.config.seed_index,
                    "n_eval": int(n_eval),
                    "hv": hv,
                    **{f"min_{c}": v for c, v in zip(fcols, mins, strict=True)},
                }
            )
    return pd.DataFrame(rows)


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


def pick_solution(run: StoredRun, pick: str, ideal: np.ndarray, nadir: np.ndarray) -> np.ndarray:
    """Decision vector (n_var,) of the knee or of the minimum of f2 / f3 in the run's front."""
    f = run.objectives()
    x = run.decisions()
    if pick == "knee":
        idx = int(np.argmin(np.linalg.norm(normalize(f, ideal, nadir), axis=1)))
    elif pick in ("min-f1", "min-f2", "min-f3"):
        idx = int(np.argmin(f[:, int(pick[-1]) - 1]))
    else:
        raise ValueError(f"pick={pick!r}; use knee, min-f1, min-f2 or min-f3")
    return x[idx]


@functools.lru_cache(maxsize=8)
def _robot_problem(name: str, options_json: str) -> Any:
    """One problem object (and so one VM trace function) per configuration, reused."""
    return problems.get_problem(name, **as_tuples(json.loads(options_json)))


def problem_of(run: StoredRun) -> Any:
    """The run's problem, rebuilt from its stored options (cached per configuration)."""
    cfg = run.config.problem
    plugins.resolve("problems", cfg.name)
    return _robot_problem(cfg.name, json.dumps(dict(cfg.options), sort_keys=True))


def draws_trajectories(run: StoredRun) -> bool:
    """Whether the run's problem has trajectories to draw (a trajectory problem)."""
    try:
        return isinstance(problem_of(run), TrajectoryProblem)
    except ValueError:
        return False


#: Simulations kept for the figures of one solution: (problem, x bytes) -> (problem, sim).
_SIMULATIONS: OrderedDict[tuple[int, bytes], tuple[TrajectoryProblem, Simulation]] = OrderedDict()
_SIMULATIONS_LOCK = threading.Lock()
_SIMULATIONS_KEPT = 8


def simulation(problem: TrajectoryProblem, x: np.ndarray) -> Simulation:
    """``problem.simulate(x)`` for ``x`` (n_var,), remembered for the last few (problem, x)
    pairs: ``bench plot`` draws a trajectory and an arm figure of each solution, and the two
    must show the same rollout without running it twice. The entry keeps the problem alive,
    so its ``id`` in the key cannot be reused by another object while it is cached."""
    xi = np.ascontiguousarray(x, dtype=float).ravel()
    key = (id(problem), xi.tobytes())
    with _SIMULATIONS_LOCK:
        hit = _SIMULATIONS.get(key)
        if hit is not None and hit[0] is problem:
            _SIMULATIONS.move_to_end(key)
            return hit[1]
    sim = problem.simulate(xi)
    with _SIMULATIONS_LOCK:
        _SIMULATIONS[key] = (problem, sim)
        while len(_SIMULATIONS) > _SIMULATIONS_KEPT:
            _SIMULATIONS.popitem(last=False)
    return sim


def _solution_simulation(
    problem: TrajectoryProblem, x: np.ndarray, sim: Simulation | None
) -> Simulation:
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError(f"{problem!r} is not a trajectory problem: no trajectory to draw")
    if sim is None:
        return simulation(problem, x)
    if not np.array_equal(sim.x, np.asarray(x, dtype=float).ravel()):
        raise ValueError(
            f"sim is the rollout of x={sim.x.tolist()}, not of x={np.asarray(x).tolist()}; "
            "pass the simulation of the same decision vector (or none)"
        )
    return sim


def trajectory_figure(
    problem: TrajectoryProblem, x: np.ndarray, title: str = "", *, sim: Simulation | None = None
) -> Figure:
    """Joint angles with the limits, rates, jerks, end-effector position and orientation
    against the target, and link clearances over time (the paper's Figs. 8, 10-12) for one
    decision vector ``x`` (n_var,). ``sim`` is ``problem.simulate(x)`` if already computed.

    Joint limits are dotted lines: one black pair when every joint has the same limits,
    otherwise each joint's pair in that joint's colour."""
    sim = _solution_simulation(problem, x, sim)
    fig = Figure(figsize=(15, 7.5))
    axes = fig.subplots(2, 3)
    t = sim.t
    ax = axes[0, 0]
    joints = ax.plot(t, np.rad2deg(sim.q))
    ax.set_ylabel("joint angle (deg); dotted: limits")
    q_min, q_max = problem.robot.q_min, problem.robot.q_max
    if np.all(q_min == q_min[0]) and np.all(q_max == q_max[0]):
        for limit in (q_min[0], q_max[0]):
            ax.axhline(np.rad2deg(limit), color="k", ls=":", lw=0.8)
    else:  # a shared colour would not say whose limit a line is
        for line, lo, hi in zip(joints, q_min, q_max, strict=True):
            for limit in (lo, hi):
                ax.axhline(np.rad2deg(limit), color=line.get_color(), ls=":", lw=0.9)
    ax.legend(joints, [f"q{i + 1}" for i in range(sim.q.shape[1])], fontsize=7, ncol=2)
    rates = axes[0, 1].plot(t, np.rad2deg(sim.qd))
    v_max = problem.robot.velocity_max
    if np.isfinite(v_max).any():  # the speed limits of g4, in each joint's colour
        for line, limit in zip(rates, v_max, strict=True):
            if np.isfinite(limit):
                for sign in (-1, 1):
                    axes[0, 1].axhline(
                        sign * np.rad2deg(limit), color=line.get_color(), ls=":", lw=0.9
                    )
        axes[0, 1].set_ylabel("joint rate (deg/s); dotted: limits")
    else:
        axes[0, 1].set_ylabel("joint rate (deg/s)")
    axes[0, 2].plot(t, sim.qddd)
    axes[0, 2].set_ylabel("joint jerk (rad/s³)")
    for k, name in enumerate("xyz"):
        line = axes[1, 0].plot(t, sim.ee_position[:, k], label=name)[0]
        axes[1, 0].plot(t, sim.target_position[:, k], ls="--", lw=0.8, color=line.get_color())
    axes[1, 0].set_ylabel("end-effector position (m); dashed: target")
    axes[1, 0].legend(fontsize=7)
    # roll-pitch-yaw of the achieved pose on the target's branch: near ±180° the two can sit
    # 360° apart while the poses agree
    achieved = sim.target_rpy + (sim.ee_rpy - sim.target_rpy + np.pi) % (2 * np.pi) - np.pi
    for k, name in enumerate("αβγ"):
        line = axes[1, 1].plot(t, np.rad2deg(achieved[:, k]), label=name)[0]
        axes[1, 1].plot(
            t, np.rad2deg(sim.target_rpy[:, k]), ls="--", lw=0.8, color=line.get_color()
        )
    axes[1, 1].set_ylabel("end-effector roll/pitch/yaw (deg); dashed: target")
    axes[1, 1].legend(fontsize=7)
    axes[1, 2].plot(t, sim.link_clearance)
    axes[1, 2].axhline(0, color="r", lw=0.8)
    axes[1, 2].set_ylabel("clearance to the obstacle (m)")
    axes[1, 2].legend(list(sim.link_names), fontsize=7)
    for a in axes.ravel():
        a.set_xlabel("time (s)")
        a.grid(alpha=0.3)
    fig.suptitle(
        f"{title}: F = {np.array2string(sim.F, precision=4)}, d_min = {sim.clearance.min():.4f} m"
    )
    return fig


@functools.lru_cache(maxsize=16)
def _node_function(robot: RobotModel, numerics: int) -> ca.Function:
    """``q (n) -> P (3 × n_nodes)``: the collision nodes (base frame, m) in ``robot.nodes``
    order, built by the rollout's own code (:func:`problems.planning.rollout._ik_point`: the
    numerics' sin/cos, :func:`forward_kinematics`, :func:`node_positions`),
    so the figure draws the links exactly where the clearance is measured."""
    q = ca.SX.sym("q", robot.n_joints)
    nodes = node_positions(robot, forward_kinematics(robot, q, sincos_for(numerics)))
    return ca.Function("arm_nodes", [q], [ca.horzcat(*(nodes[nd.name] for nd in robot.nodes))])


def arm_node_positions(
    problem_or_robot: TrajectoryProblem | RobotModel, q: np.ndarray
) -> dict[str, np.ndarray]:
    """Base-frame position (m) of every collision node, by name, at joint angles ``q`` (rad):
    (n,) gives (3,) per node, (k, n) gives (k, 3).

    A node's offset is expressed in its frame's own axes (``p_frame + R_frame @ offset``), as
    in the clearance the rollout computes; with a problem, its sin/cos numerics are used too,
    with a bare robot those of the default :class:`PlanningSettings`."""
    if isinstance(problem_or_robot, TrajectoryProblem):
        robot, numerics = problem_or_robot.robot, problem_or_robot.settings.numerics
    else:
        robot, numerics = problem_or_robot, PlanningSettings().numerics
    qs = np.asarray(q, dtype=float)
    if qs.shape[-1] != robot.n_joints or qs.ndim not in (1, 2):
        raise ValueError(
            f"q has shape {qs.shape}; expected ({robot.n_joints},) or (k, {robot.n_joints}) "
            f"joint angles of {robot.name!r} in rad"
        )
    fn = _node_function(robot, numerics)
    rows = np.stack([np.array(fn(row), dtype=float).T for row in np.atleast_2d(qs)])
    names = [nd.name for nd in robot.nodes]
    return {name: (rows[:, k] if qs.ndim == 2 else rows[0, k]) for k, name in enumerate(names)}


def arm_figure(
    problem: TrajectoryProblem,
    x: np.ndarray,
    title: str = "",
    snapshots: int = 6,
    *,
    sim: Simulation | None = None,
) -> Figure:
    """Snapshots of the arm's capsule axes along the motion of decision vector ``x`` (n_var,),
    the tool path and the obstacles (the paper's Fig. 9), in metres at true scale: the three
    axes have the same metres per unit of length, so a sphere looks like a sphere. ``sim``
    is ``problem.simulate(x)`` if already computed."""
    sim = _solution_simulation(problem, x, sim)
    robot = problem.robot
    fig = Figure(figsize=(7, 7))
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim.t) - 1, snapshots).astype(int)
    nodes = arm_node_positions(problem, sim.q[idx])
    cmap = mpl.colormaps["viridis"]
    for k, n in enumerate(idx):
        c = cmap(k / max(1, snapshots - 1))
        for cap in robot.capsules:
            a, b = nodes[cap.start][k], nodes[cap.end][k]
            ax.plot(
                *zip(a, b, strict=True),
                color=c,
                lw=3,
                label=f"t = {sim.t[n]:.3g} s" if cap is robot.capsules[0] else None,
            )
    ax.plot(*sim.ee_position.T, color="k", lw=1, ls="--", label="tool path")
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    obstacles = problem.settings.obstacles
    for obs in obstacles:
        cx, cy, cz = obs.center
        r = obs.radius
        ax.plot_surface(
            cx + r * np.cos(u) * np.sin(v),
            cy + r * np.sin(u) * np.sin(v),
            cz + r * np.cos(v),
            color="r",
            alpha=0.35,
        )
    # true scale: limits around everything drawn (plus the links' radius, which the lines do
    # not show), and a box whose sides are proportional to the limits' spans
    points = [*nodes.values(), sim.ee_position]
    points += [
        np.asarray(o.center) + o.radius * np.vstack([-np.eye(3), np.eye(3)]) for o in obstacles
    ]
    cloud = np.vstack(points)
    radius = max([c.radius for c in robot.capsules] + [s.radius for s in robot.spheres] + [0.0])
    pad = radius + 0.03 * float(np.ptp(cloud, axis=0).max())
    lo, hi = cloud.min(axis=0) - pad, cloud.max(axis=0) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-6)))
    # one tick spacing on all three axes, so the grid cells are squares (the scale made
    # visible); the shortest side, which has room for the fewest labels, sets it
    step = MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]).tick_values(0, float(np.min(hi - lo)))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MultipleLocator(float(step[1] - step[0])))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{title}: arm snapshots and obstacle, true scale")
    return fig
