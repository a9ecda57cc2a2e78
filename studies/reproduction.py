"""``python -m studies reproduce``: the study of Liu et al. (2022), Sect. 6, on our reconstruction.

One experiment (stored like any other, so a second call reuses every finished run): the
paper's MOPSO (n_P = 1000, n_R = 1500, c1 = c2 = 2.05, 101,000 evaluations = the initial swarm
and 100 flights, an archive checkpoint after every flight) and NSGA-II at the same budget with
populations 100 (its default) and 1000, 10 seeds each, on ``paper``. From it:

* the paper's Figs. 6–12 (:mod:`studies.paper_figures`; Fig. 9 is
  :func:`benchmark.figures.robot.arm_figure`);
* S2 and S3 as the paper chooses them — the feasible non-dominated solutions with minimum f2
  and minimum f3 — taken from the union of the MOPSO's fronts over all seeds (each seed's own
  S2/S3 enter the claims table, as medians over seeds), beside the paper's Table 2;
* a claims table (:data:`studies.claims.CLAIMS`): each qualitative claim of Sect. 6
  as a measurable statement, the measured
  outcome with a bootstrap 95 % interval over seeds, and a verdict;
* the comparison with NSGA-II by the statistics of ``bench report``;

written as ``<docs>/reproduction.md`` with its figures as small PNGs in
``<docs>/reproduction/``. Absolute values differ from the paper's because the arm's geometry
is reconstructed (docs/spec.md §9); the document says so.
"""

from __future__ import annotations

import datetime as dt
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from moocore import is_nondominated

from benchmark import atomic
from benchmark.analysis import selection
from benchmark.analysis.report import algorithm_label
from benchmark.api import run_experiment
from benchmark.figures import objectives, robot, views
from benchmark.paths import docs_dir
from benchmark.results import Results
from benchmark.store import StoredRun
from benchmark.store.runs import environment
from problems.measure.perf import cpu_model
from problems.planning.problem import Simulation, TrajectoryProblem
from studies import paper_figures
from studies.claims import Claim, Evidence, assess
from studies.reproduction_config import ReproductionConfig

#: The paper's reported values (Table 2 and the text of Sect. 6).
PAPER_TABLE2 = {
    "S2": {
        "T": (3.58e3, 5.42e3, 5.87e3, 3.55e3, 8.01e3, 5.78e3),
        "phi": (-1.59, -0.51, -1.58, 1.26, 0.64, -1.56),
        "F": (0.19, 0.05, 2.08e5),
        "d_min": 0.0597,
    },
    "S3": {
        "T": (3.29e3, 5.12e3, 6.80e3, 2.90e3, 8.05e3, 6.25e3),
        "phi": (-1.39, -0.27, -1.57, 1.51, 0.86, -1.58),
        "F": (10.23, 58.08, 2.79e4),
        "d_min": 0.0014,
    },
}


@dataclass
class Selected:
    """S2 or S3: where it came from, its decision and objective vectors and its simulation."""

    name: str
    seed: int
    x: np.ndarray
    f: np.ndarray
    sim: Simulation


@dataclass
class Reproduction:
    config: ReproductionConfig
    results: Results
    mopso: str
    selected: dict[str, Selected]
    claims: list[Claim]
    figures: dict[str, Figure] = field(default_factory=dict)
    seconds: float = 0.0


def select(runs: Sequence[StoredRun]) -> dict[str, tuple[int, np.ndarray, np.ndarray]]:
    """S2 and S3 of the union of the runs' fronts: (seed, x, f) of the feasible non-dominated
    solutions with minimum f2 and minimum f3 (the stored fronts are feasible already)."""
    fs, xs, seeds = [], [], []
    for run in runs:
        if len(run.front):
            fs.append(run.objectives())
            xs.append(run.decisions())
            seeds += [run.config.seed_index] * len(run.front)
    if not fs:
        raise ValueError("no MOPSO run found a feasible solution: nothing to select")
    f, x, s = np.vstack(fs), np.vstack(xs), np.asarray(seeds)
    keep = is_nondominated(f)
    f, x, s = f[keep], x[keep], s[keep]
    out = {}
    for name, col in (("S2", 1), ("S3", 2)):
        i = int(np.argmin(f[:, col]))
        out[name] = (int(s[i]), x[i], f[i])
    return out


def reproduce(
    config: ReproductionConfig, progress: Callable[[str], None] | None = None
) -> Reproduction:
    """Run (or reuse) the study and measure everything the report shows."""
    say = progress or (lambda _m: None)
    start = time.perf_counter()
    exp = config.experiment()
    say(f"running (or reusing) {len(exp.algorithms)} algorithms x {config.seeds} seeds ...")
    ran = run_experiment(exp, jobs=config.jobs, progress=progress is not None)
    # the study compares its own runs with each other, as the paper's figures do: normalised
    # by the union of its fronts (docs/reproduction.md says so), not by robot-v2
    results = Results(ran.directory, keys=ran.keys, reference="union", campaign=ran.campaign)
    runs = results.runs
    mopso_runs = [r for r in runs if r.config.algorithm.name == "mopso"]
    mopso = algorithm_label(mopso_runs[0])
    problem = robot.problem_of(mopso_runs[0])
    if not isinstance(problem, TrajectoryProblem):
        raise TypeError("the reproduction needs the robot problem")
    say("selecting S2 and S3 and decoding their trajectories ...")
    chosen = select(mopso_runs)
    selected = {
        name: Selected(name, seed, x, f, problem.simulate(x))
        for name, (seed, x, f) in chosen.items()
    }
    per_seed: dict[int, dict[str, Simulation]] = {}
    for run in mopso_runs:
        if len(run.front):
            picks = select([run])
            per_seed[run.config.seed_index] = {n: problem.simulate(p[1]) for n, p in picks.items()}
    anytime = results.anytime()
    anytime = anytime[anytime.algorithm == mopso]
    evidence = Evidence(
        runs=mopso_runs,
        anytime=anytime,
        per_seed=per_seed,
        selected={name: sel.sim for name, sel in selected.items()},
        q_min=problem.robot.q_min,
        q_max=problem.robot.q_max,
        summary=results.summary(),
        mopso=mopso,
    )
    claims = assess(evidence)
    rep = Reproduction(config, results, mopso, selected, claims)
    rep.figures = _figures(rep, mopso_runs, anytime, problem)
    rep.seconds = time.perf_counter() - start
    return rep


def _figures(
    rep: Reproduction,
    mopso_runs: Sequence[StoredRun],
    anytime: pd.DataFrame,
    problem: TrajectoryProblem,
) -> dict[str, Figure]:
    labels = objectives.objective_labels(mopso_runs[0], 3)
    sims = {name: sel.sim for name, sel in rep.selected.items()}
    median = selection.best_median_runs(rep.results).get(rep.mopso, mopso_runs[0])
    swarm = median.last_batch
    swarm_f = swarm_collides = None
    if swarm is not None:
        swarm_f = swarm[[c for c in swarm.columns if c.startswith("f")]].to_numpy(dtype=float)
        swarm_collides = swarm["g0"].to_numpy(dtype=float) > 0
    figs = {
        "fig6_min_objectives": paper_figures.min_objectives_over_flights(
            anytime, labels, rep.config.pop
        ),
        "fig7_front": paper_figures.front_with_swarm(
            median.objectives(),
            swarm_f,
            swarm_collides,
            labels,
            f"{rep.mopso}, seed {median.config.seed_index} (median hypervolume): front and "
            "last swarm",
        ),
        "fig8_clearance": paper_figures.clearances(sims),
        "fig10_end_effector": paper_figures.end_effector_pose(sims),
        "fig11_joint_angles": paper_figures.joint_angles(
            sims, problem.robot.q_min, problem.robot.q_max
        ),
        "fig12_joint_velocities": paper_figures.joint_velocities(sims),
    }
    for name, sel in rep.selected.items():
        figs[f"fig9_arm_{name}"] = robot.arm_figure(problem, sel.x, f"{name}", sim=sel.sim)
    figs["anytime_hv"] = views.anytime(rep.results)
    return figs


def _git_commit() -> str:
    commit = environment()["git_commit"]  # the one the records carry
    return commit[:7] if commit else "unknown"


def _vec(values: Any, scale: float = 1.0, digits: int = 2) -> str:
    return "[" + ", ".join(f"{v / scale:.{digits}f}" for v in values) + "]"


def _runs_note(rep: Reproduction) -> str:
    campaign = rep.results.campaign
    if campaign is None:
        return "from stored runs"
    return f"{campaign.ran} runs computed and {campaign.skipped_done} reused from the store"


def _or_dash(value: float, spec: str) -> str:
    """``value`` formatted, or "–" where it is undefined (the best algorithm's own p, A12)."""
    return format(value, spec) if np.isfinite(value) else "–"


def _f(values: Any) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def markdown(rep: Reproduction, command: str, image_dir: str) -> str:
    """The reproduction report as Markdown, images linked under ``image_dir``: the sections
    of :data:`SECTIONS` in order (the heading and set-up, then one section per part of the
    paper's Sect. 6, the claims and the comparison with NSGA-II)."""
    lines = _heading(rep, command)
    for section in SECTIONS:
        lines += section(rep, image_dir)
    return "\n".join(lines)


def _heading(rep: Reproduction, command: str) -> list[str]:
    """Title, how the page was made, and why absolute values differ."""
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    machine = f"{cpu_model()}, {os.cpu_count()} cores"
    return [
        "# Reproducing Liu et al. (2022), Sect. 6, on the reconstructed arm",
        "",
        f"Generated by `{command}` on {now} (commit {_git_commit()}, {machine}) in "
        f"{rep.seconds:.0f} s, {_runs_note(rep)}. Rerun the command to regenerate this page and "
        "its figures; finished runs are reused from the store.",
        "",
        "**Absolute values differ from the paper's.** Section 2 and Fig. 5 of the paper (the "
        "arm's geometry) are lost; the arm is reconstructed (docs/spec.md §9) so "
        "that the paper's start pose and obstacle make sense, but its link lengths, masses and "
        "inertias are not the paper's. What can be compared is the shape of the results and "
        "the paper's qualitative claims.",
        "",
    ]


def _setup(rep: Reproduction, image_dir: str) -> list[str]:
    """The paper's set-up beside ours."""
    cfg = rep.config
    return [
        "## Set-up",
        "",
        "| | paper | here |",
        "|---|---|---|",
        f"| optimiser | MOPSO, n_P = 1000, n_R = 1500, C1 = C2 = 2.05 | `{rep.mopso}`, n_P = "
        f"{cfg.pop}, n_R = {cfg.archive}, c1 = c2 = 2.05 |",
        f"| budget | not stated (Fig. 6 shows the iterations) | {cfg.budget:,} evaluations "
        f"({cfg.budget // cfg.pop - 1} flights), a checkpoint after every flight |",
        f"| seeds | one run shown | {cfg.seeds} |",
        f"| grid | not stated | N = {cfg.n_steps} steps over 40 s |",
        f"| comparison | none | NSGA-II, population {', '.join(map(str, cfg.nsga2_pops))}, "
        "same budget |",
        "",
    ]


def _fig6(rep: Reproduction, image_dir: str) -> list[str]:
    return [
        "## Fig. 6: minimum objective values during the iterations",
        "",
        f"![Fig. 6]({image_dir}/fig6_min_objectives.png)",
        "",
    ]


def _fig7(rep: Reproduction, image_dir: str) -> list[str]:
    return [
        "## Fig. 7: the Pareto front and the last swarm",
        "",
        "The run with the median hypervolume; red particles of the last flight avoid the "
        "obstacle, blue ones collide (they carry the penalty λ2 = 10 in f1), crosses are the "
        "front (the feasible non-dominated set of everything the run evaluated).",
        "",
        f"![Fig. 7]({image_dir}/fig7_front.png)",
        "",
    ]


def _table2(rep: Reproduction, image_dir: str) -> list[str]:
    """The paper's Table 2 (S2 and S3) beside ours."""
    lines = [
        "## Table 2: S2 and S3",
        "",
        "S2 and S3 are the feasible non-dominated solutions with minimum f2 and minimum f3 of "
        f"the union of the {rep.config.seeds} seeds' fronts (the seed each came from in "
        "brackets); the claims table uses each seed's own S2 and S3 and reports medians.",
        "",
        "| | T (×10³ s) | φ (rad) | F = (f1, f2, f3) | d_min (m) |",
        "|---|---|---|---|---|",
    ]
    for name in ("S2", "S3"):
        p = PAPER_TABLE2[name]
        s = rep.selected[name]
        lines.append(
            f"| {name}, paper | {_vec(p['T'], 1e3)} | {_vec(p['phi'])} | {_f(p['F'])} | "
            f"{p['d_min']:.4f} |"
        )
        lines.append(
            f"| {name}, here (seed {s.seed}) | {_vec(s.x[:6], 1e3)} | {_vec(s.x[6:])} | "
            f"{_f(s.f)} | {s.sim.clearance.min():.4f} |"
        )
    lines += [
        "",
        "The paper's S3 has f1 = 10.23 although its d_min = 0.0014 m > 0: by Eq. 16 f1 "
        "includes λ2 = 10 only for a collision, so the paper's reported f1 and d_min of S3 "
        "contradict each other (here f1 of a collision-free solution is mean Σ|q̇| − λ1·d_min).",
        "",
    ]
    return lines


def _trajectories(rep: Reproduction, image_dir: str) -> list[str]:
    return [
        "## Figs. 8–12: the trajectories of S2 and S3",
        "",
        f"![Fig. 8]({image_dir}/fig8_clearance.png)",
        "",
        f"![Fig. 9, S2]({image_dir}/fig9_arm_S2.png) ![Fig. 9, S3]({image_dir}/fig9_arm_S3.png)",
        "",
        f"![Fig. 10]({image_dir}/fig10_end_effector.png)",
        "",
        f"![Fig. 11]({image_dir}/fig11_joint_angles.png)",
        "",
        f"![Fig. 12]({image_dir}/fig12_joint_velocities.png)",
        "",
    ]


def _claims(rep: Reproduction, image_dir: str) -> list[str]:
    """One row per claim of :data:`~studies.claims.CLAIMS`, as measured."""
    return [
        "## Claims of Sect. 6",
        "",
        "Intervals: 95 % percentile bootstrap of the median over seeds (2000 resamples).",
        "",
        "| claim | measured as | outcome | verdict |",
        "|---|---|---|---|",
        *(f"| {c.claim} | {c.measure} | {c.outcome} | **{c.verdict}** |" for c in rep.claims),
        "",
    ]


def _comparison(rep: Reproduction, image_dir: str) -> list[str]:
    """NSGA-II at the same budget, by the statistics of ``bench report``."""
    summary = rep.results.summary()
    hv = summary[summary.indicator.isin(["hv", "igd_plus"])]
    lines = [
        "## Was MOPSO a good choice? NSGA-II at the same budget",
        "",
        "Statistics of `bench report` (normalised hypervolume and IGD+ against the union of "
        "all runs' fronts; Holm-corrected Wilcoxon rank-sum p-value against the best, Vargha–"
        "Delaney A12):",
        "",
        "| indicator | algorithm | n | median | IQR | p (Holm) | A12 |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, row in hv.iterrows():
        lines.append(
            f"| {row.indicator} | {row.algorithm} | {row.n} | {row['median']:.4g} | "
            f"{row.iqr:.3g} | {_or_dash(row.p_holm, '.3g')} | {_or_dash(row.a12, '.2f')} |"
        )
    lines += ["", f"![hypervolume over evaluations]({image_dir}/anytime_hv.png)", ""]
    return lines


#: The page's sections after its heading, in order: each gives its lines (ending with a blank
#: one) from the study and the folder its images are linked under.
SECTIONS: tuple[Callable[[Reproduction, str], list[str]], ...] = (
    _setup,
    _fig6,
    _fig7,
    _table2,
    _trajectories,
    _claims,
    _comparison,
)


def write(rep: Reproduction, command: str) -> Path:
    """Write ``<docs>/reproduction.md`` and its PNGs (each atomically); returns the page."""
    docs = Path(rep.config.docs) if rep.config.docs is not None else docs_dir()
    images = docs / "reproduction"
    for stem, fig in rep.figures.items():
        with atomic.atomic_path(images / f"{stem}.png") as tmp:
            fig.savefig(tmp, dpi=80, bbox_inches="tight")
    return atomic.write_text(
        docs / "reproduction.md", markdown(rep, command, "reproduction") + "\n"
    )
