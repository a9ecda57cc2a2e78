"""``bench plot``: figures drawn from the run store only (PNG and PDF under
``<out>/<experiment>/plots/``).

* ``fronts_<problem>``: feasible fronts of every algorithm, 3-D scatter plus the pairwise
  projections (the paper's Fig. 7 is f2 vs f3); the best-median run by hypervolume or all runs.
* ``anytime_<problem>``: hypervolume (normalised as in the report) against evaluations, median
  and IQR band per algorithm; ``minobj_<problem>``: the minimum of each objective in the
  archive against evaluations (the paper's Fig. 6).
* ``box_<problem>``: each indicator over seeds.
* ``trajectory_<problem>_<algorithm>_<pick>`` (robot problems): for the knee (closest to the
  ideal point after normalisation), or the minimum of f2 or f3 (the paper's S2, S3) of the
  best-median run: joint angles, rates, end-effector position and orientation, clearance over
  time (Figs. 8, 10-12), and ``arm_...`` snapshots of the arm with the obstacle (Fig. 9).
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import problems
from problems.planning.problem import Simulation, TrajectoryProblem

from ..analysis.indicators import hypervolume, normalize
from ..analysis.report import REF_POINT, algorithm_label, build_report, problem_label
from ..store import RunStore, StoredRun, as_tuples

OBJECTIVE_LABELS = {
    "robot": (
        "f1: mean Σ|q̇| + obstacle term (rad/s)",
        "f2: mean Σ|q⃛| (rad/s³)",
        "f3: Σ∫(q̇τ)² dt (W² s)",
    ),
}


def _labels(family: str, m: int) -> list[str]:
    return list(OBJECTIVE_LABELS.get(family, ()))[:m] or [f"f{i + 1}" for i in range(m)]


def _save(fig: plt.Figure, folder: Path, stem: str) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = folder / f"{stem}.{ext}"
        tmp = folder / f".{stem}.{os.getpid()}.tmp.{ext}"
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
        tmp.replace(path)
        paths.append(path)
    plt.close(fig)
    return paths


def _slug(text: str) -> str:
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
                and _alg(run) == alg
                and int(run.config["seed"]["index"]) == seed
            ):
                out[str(alg)] = run
    return out


def _alg(run: StoredRun) -> str:
    return algorithm_label(run)


def plot_fronts(
    label: str, chosen: dict[str, list[StoredRun]], family: str, folder: Path
) -> list[Path]:
    m = next(
        len([c for c in r.front.columns if c.startswith("f")]) for rs in chosen.values() for r in rs
    )
    names = _labels(family, m)
    pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
    ncols = len(pairs) + (1 if m == 3 else 0)
    fig = plt.figure(figsize=(5.2 * ncols, 4.4))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    col = 1
    if m == 3:
        ax3 = fig.add_subplot(1, ncols, 1, projection="3d")
        col = 2
    axes = [fig.add_subplot(1, ncols, col + k) for k in range(len(pairs))]
    for n, (alg, runs) in enumerate(sorted(chosen.items())):
        c = colors[n % len(colors)]
        for k, run in enumerate(runs):
            f = run.objectives()
            if not len(f):
                continue
            kw = {
                "s": 10,
                "color": c,
                "alpha": 0.8 if len(runs) == 1 else 0.35,
                "label": alg if k == 0 else None,
            }
            if m == 3:
                ax3.scatter(f[:, 0], f[:, 1], f[:, 2], **kw)
            for ax, (i, j) in zip(axes, pairs, strict=True):
                ax.scatter(f[:, i], f[:, j], **kw)
    for ax, (i, j) in zip(axes, pairs, strict=True):
        ax.set_xlabel(names[i])
        ax.set_ylabel(names[j])
        ax.grid(alpha=0.3)
    if m == 3:
        ax3.set_xlabel(names[0], fontsize=7)
        ax3.set_ylabel(names[1], fontsize=7)
        ax3.set_zlabel(names[2], fontsize=7)
    axes[-1].legend(fontsize=8, loc="best")
    fig.subplots_adjust(wspace=0.4)
    fig.suptitle(f"{label}: feasible non-dominated fronts")
    return _save(fig, folder, f"fronts_{_slug(label)}")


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
            hv = (
                hypervolume(normalize(f, ideal, nadir), np.full(len(fcols), REF_POINT))
                if len(f)
                else 0.0
            )
            mins = f.min(axis=0) if len(f) else np.full(len(fcols), np.nan)
            rows.append(
                {
                    "algorithm": _alg(run),
                    "seed": run.config["seed"]["index"],
                    "n_eval": int(n_eval),
                    "hv": hv,
                    **{f"min_{c}": v for c, v in zip(fcols, mins, strict=True)},
                }
            )
    return pd.DataFrame(rows)


def plot_anytime(label: str, frame: pd.DataFrame, family: str, folder: Path) -> list[Path]:
    paths = []
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for alg, block in frame.groupby("algorithm"):
        q = block.groupby("n_eval")["hv"].quantile([0.25, 0.5, 0.75]).unstack()
        ax.plot(q.index, q[0.5], label=str(alg))
        ax.fill_between(q.index, q[0.25], q[0.75], alpha=0.2)
    ax.set_xscale("log")
    ax.set_xlabel("function evaluations")
    ax.set_ylabel(f"hypervolume (normalised, ref {REF_POINT})")
    ax.set_title(f"{label}: median and IQR over seeds")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    paths += _save(fig, folder, f"anytime_{_slug(label)}")
    mins = [c for c in frame.columns if c.startswith("min_")]
    names = _labels(family, len(mins))
    fig, axes = plt.subplots(1, len(mins), figsize=(4.6 * len(mins), 3.8))
    for ax, col, name in zip(np.atleast_1d(axes), mins, names, strict=True):
        for alg, block in frame.groupby("algorithm"):
            med = block.groupby("n_eval")[col].median()
            ax.plot(med.index, med.values, label=str(alg))
        ax.set_xscale("log")
        ax.set_xlabel("function evaluations")
        ax.set_ylabel(f"minimum {name}")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[-1].legend(fontsize=8)
    fig.suptitle(f"{label}: minimum objective values in the archive (median over seeds)")
    paths += _save(fig, folder, f"minobj_{_slug(label)}")
    return paths


def plot_boxes(label: str, tidy: pd.DataFrame, folder: Path) -> list[Path]:
    block = tidy[tidy.problem == label]
    inds = sorted(block.indicator.unique())
    fig, axes = plt.subplots(1, len(inds), figsize=(4.2 * len(inds), 3.8))
    for ax, ind in zip(np.atleast_1d(axes), inds, strict=True):
        sub = block[block.indicator == ind]
        algs = sorted(sub.algorithm.unique())
        data = [
            sub[sub.algorithm == a]["value"].replace([np.inf], np.nan).dropna().to_numpy()
            for a in algs
        ]
        ax.boxplot(data, tick_labels=algs)
        ax.set_title(ind + (" (not Pareto compliant)" if ind == "gspread" else ""), fontsize=9)
        ax.tick_params(axis="x", rotation=45, labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{label}: indicators over seeds")
    return _save(fig, folder, f"box_{_slug(label)}")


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


def plot_trajectory(run: StoredRun, x: np.ndarray, stem: str, folder: Path) -> list[Path]:
    cfg = run.config["problem"]
    problem = _robot_problem(cfg["name"], json.dumps(cfg["options"], sort_keys=True))
    if not isinstance(problem, TrajectoryProblem):
        raise ValueError(f"{cfg['name']!r} is not a robot problem: no trajectory to draw")
    sim = problem.simulate(x)
    fig, axes = plt.subplots(2, 3, figsize=(15, 7.5))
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
        f"{stem}: F = {np.array2string(sim.F, precision=4)}, d_min = {sim.clearance.min():.4f} m"
    )
    paths = _save(fig, folder, f"trajectory_{stem}")
    paths += plot_arm(problem, sim, stem, folder)
    return paths


def plot_arm(
    problem: TrajectoryProblem, sim: Simulation, stem: str, folder: Path, snapshots: int = 6
) -> list[Path]:
    from problems.robot.kinematics import kinematics_function

    robot = problem.robot
    kin = kinematics_function(robot)
    fig = plt.figure(figsize=(7, 7))
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim.t) - 1, snapshots).astype(int)
    cmap = plt.get_cmap("viridis")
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
    ax.set_title(f"{stem}: arm snapshots and obstacle")
    return _save(fig, folder, f"arm_{stem}")


def make_plots(
    root: Path, runs_mode: str = "best", picks: tuple[str, ...] = ("knee", "min-f2", "min-f3")
) -> list[Path]:
    """Every figure of the module docstring for the experiment at ``root``."""
    store = RunStore(root)
    runs = store.load_all()
    tidy, _, refs = build_report(root)
    folder = root / "plots"
    paths: list[Path] = []
    for label, ref in sorted(refs.items()):
        members = [r for r in runs if problem_label(r) == label]
        family = problems.describe(members[0].config["problem"]["name"]).family
        best = best_median_runs(members, tidy, label)
        if runs_mode == "all":
            chosen: dict[str, list[StoredRun]] = {}
            for r in members:
                chosen.setdefault(_alg(r), []).append(r)
        else:
            chosen = {a: [r] for a, r in best.items()}
        paths += plot_fronts(label, chosen, family, folder)
        paths += plot_anytime(label, anytime_frames(members, ref.ideal, ref.nadir), family, folder)
        paths += plot_boxes(label, tidy, folder)
        if family == "robot":
            for alg, run in sorted(best.items()):
                if not len(run.front):
                    continue
                for pick in picks:
                    x = pick_solution(run, pick, ref.ideal, ref.nadir)
                    paths += plot_trajectory(run, x, f"{_slug(label)}_{_slug(alg)}_{pick}", folder)
    return paths
