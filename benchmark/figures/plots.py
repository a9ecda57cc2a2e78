"""Figures of stored runs: functions of data that return a matplotlib ``Figure``.

They never touch pyplot's global state (a notebook shows and restyles what they return);
:func:`save_figure` writes one as PNG and PDF. :class:`benchmark.results.Results` composes
them per problem, and ``bench plot`` saves that set under ``<out>/<experiment>/plots/``:

* ``fronts_<problem>``: feasible fronts of every algorithm, 3-D scatter plus the pairwise
  projections (the paper's Fig. 7 is f2 vs f3); the best-median run by hypervolume or all runs.
* ``anytime_<problem>``: hypervolume (normalised as in the report) against evaluations, median
  and IQR band per algorithm; ``minobj_<problem>``: the minimum of each objective in the
  archive against evaluations (the paper's Fig. 6).
* ``box_<problem>``: each indicator over seeds (undefined runs counted under the names).
* ``trajectory_<problem>_<algorithm>_<pick>`` (trajectory problems): for the knee (closest to
  the ideal point after normalisation), or the minimum of f2 or f3 (the paper's S2, S3) of the
  best-median run: joint angles, rates, end-effector position and orientation, clearance over
  time (Figs. 8, 10-12), and ``arm_...`` snapshots of the arm with the obstacle (Fig. 9).
"""

from __future__ import annotations

import functools
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

import problems
from problems.planning.problem import TrajectoryProblem

from .. import indicators, plugins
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


def save_figure(fig: Figure, folder: Path, stem: str) -> list[Path]:
    """Write ``fig`` as ``stem.png`` and ``stem.pdf`` in ``folder`` (atomically) and return
    the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = folder / f"{stem}.{ext}"
        tmp = folder / f".{stem}.{os.getpid()}.tmp.{ext}"
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
        tmp.replace(path)
        paths.append(path)
    return paths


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


def fronts_figure(
    fronts: Mapping[str, Sequence[np.ndarray]], labels: Sequence[str], title: str = ""
) -> Figure:
    """Fronts per algorithm: ``fronts[alg]`` is a list of (n, m) objective arrays (one per
    run). A 3-D scatter for three objectives plus every pairwise projection (the paper's
    Fig. 7 is f2 against f3)."""
    m = next((len(f[0]) for fs in fronts.values() for f in fs if len(f)), len(labels))
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    ncols = len(pairs) + (1 if m == 3 else 0)
    fig = Figure(figsize=(5.2 * ncols, 4.4))
    colors = mpl.rcParams["axes.prop_cycle"].by_key()["color"]
    ax3 = fig.add_subplot(1, ncols, 1, projection="3d") if m == 3 else None
    first = 2 if m == 3 else 1
    axes = [fig.add_subplot(1, ncols, first + k) for k in range(len(pairs))]
    for n, (alg, arrays) in enumerate(sorted(fronts.items())):
        for k, f in enumerate(arrays):
            if not len(f):
                continue
            kw = {
                "s": 10,
                "color": colors[n % len(colors)],
                "alpha": 0.8 if len(arrays) == 1 else 0.35,
                "label": alg if k == 0 else None,
            }
            if ax3 is not None:
                ax3.scatter(f[:, 0], f[:, 1], f[:, 2], **kw)
            for ax, (i, j) in zip(axes, pairs, strict=True):
                ax.scatter(f[:, i], f[:, j], **kw)
    for ax, (i, j) in zip(axes, pairs, strict=True):
        ax.set_xlabel(labels[i])
        ax.set_ylabel(labels[j])
        ax.grid(alpha=0.3)
    if ax3 is not None:
        ax3.set_xlabel(labels[0], fontsize=7)
        ax3.set_ylabel(labels[1], fontsize=7)
        ax3.set_zlabel(labels[2], fontsize=7)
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
    x = run.front[[c for c in run.front.columns if c.startswith("x")]].to_numpy(dtype=float)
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


def trajectory_figure(problem: TrajectoryProblem, x: np.ndarray, title: str = "") -> Figure:
    """Joint angles with the limits, rates, jerks, end-effector position and orientation
    against the target, and link clearances over time (the paper's Figs. 8, 10-12) for one
    decision vector ``x`` (n_var,)."""
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError(f"{problem!r} is not a trajectory problem: no trajectory to draw")
    sim = problem.simulate(x)
    fig = Figure(figsize=(15, 7.5))
    axes = fig.subplots(2, 3)
    t = sim.t
    ax = axes[0, 0]
    ax.plot(t, np.rad2deg(sim.q))
    ax.set_ylabel("joint angle (deg)")
    ax.axhline(np.rad2deg(problem.robot.q_max[0]), color="k", ls=":", lw=0.8)
    ax.axhline(np.rad2deg(problem.robot.q_min[0]), color="k", ls=":", lw=0.8)
    ax.legend([f"q{i + 1}" for i in range(sim.q.shape[1])], fontsize=7, ncol=2)
    axes[0, 1].plot(t, np.rad2deg(sim.qd))
    axes[0, 1].set_ylabel("joint rate (deg/s)")
    axes[0, 2].plot(t, sim.qddd)
    axes[0, 2].set_ylabel("joint jerk (rad/s³)")
    for k, name in enumerate("xyz"):
        line = axes[1, 0].plot(t, sim.ee_position[:, k], label=name)[0]
        axes[1, 0].plot(t, sim.target_position[:, k], ls="--", lw=0.8, color=line.get_color())
    axes[1, 0].set_ylabel("end-effector position (m); dashed: target")
    axes[1, 0].legend(fontsize=7)
    for k, name in enumerate("αβγ"):
        line = axes[1, 1].plot(t, np.rad2deg(sim.ee_rpy[:, k]), label=name)[0]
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


def arm_figure(
    problem: TrajectoryProblem, x: np.ndarray, title: str = "", snapshots: int = 6
) -> Figure:
    """Snapshots of the arm's capsules along the motion of decision vector ``x``, the tool
    path and the obstacles (the paper's Fig. 9), in metres."""
    from problems.robot.kinematics import kinematics_function

    sim = problem.simulate(x)
    robot = problem.robot
    kin = kinematics_function(robot)
    fig = Figure(figsize=(7, 7))
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim.t) - 1, snapshots).astype(int)
    cmap = mpl.colormaps["viridis"]
    for k, n in enumerate(idx):
        _, pos, _ = kin(sim.q[n])
        frames = np.array(pos)
        nodes = {nd.name: frames[:, nd.frame] + np.asarray(nd.offset) for nd in robot.nodes}
        c = cmap(k / max(1, snapshots - 1))
        for cap in robot.capsules:
            a, b = nodes[cap.start], nodes[cap.end]
            ax.plot(
                *zip(a, b, strict=True),
                color=c,
                lw=3,
                label=f"t = {sim.t[n]:.0f} s" if cap is robot.capsules[0] else None,
            )
    ax.plot(*sim.ee_position.T, color="k", lw=1, ls="--", label="tool path")
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    for obs in problem.settings.obstacles:
        cx, cy, cz = obs.center
        r = obs.radius
        ax.plot_surface(
            cx + r * np.cos(u) * np.sin(v),
            cy + r * np.sin(u) * np.sin(v),
            cz + r * np.cos(v),
            color="r",
            alpha=0.35,
        )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 1.4))
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{title}: arm snapshots and obstacle")
    return fig
