"""``bench reproduce``: the study of Liu et al. (2022), Sect. 6, on our reconstruction.

One experiment (stored like any other, so a second call reuses every finished run): the
paper's MOPSO (n_P = 1000, n_R = 1500, c1 = c2 = 2.05, 101,000 evaluations = the initial swarm
and 100 flights, an archive checkpoint after every flight) and NSGA-II at the same budget with
populations 100 (its default) and 1000, 10 seeds each, on ``paper``. From it:

* the paper's Figs. 6–12 (:mod:`benchmark.figures.paper`; Fig. 9 is
  :func:`benchmark.figures.plots.arm_figure`);
* S2 and S3 as the paper chooses them — the feasible non-dominated solutions with minimum f2
  and minimum f3 — taken from the union of the MOPSO's fronts over all seeds (each seed's own
  S2/S3 enter the claims table, as medians over seeds), beside the paper's Table 2;
* a claims table: each qualitative claim of Sect. 6 as a measurable statement, the measured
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
from scipy import stats

from problems.planning.problem import Simulation, TrajectoryProblem

from .. import atomic
from ..analysis.report import algorithm_label
from ..api import run_experiment
from ..figures import paper as paper_figures
from ..figures import plots
from ..paths import docs_dir
from ..results import Results
from ..store import StoredRun
from ..store.runs import environment
from .perf import cpu_model
from .reproduction_config import ReproductionConfig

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
#: f2^min / f2^max and f3^min / f3^max on the paper's front (Sect. 6)
PAPER_RATIOS = {"f2": 0.05 / 76.22, "f3": 2.79e4 / 2.08e5}
#: a joint "approaches" its limit when it comes this close (deg)
NEAR_LIMIT_DEG = 5.0


@dataclass(frozen=True)
class Claim:
    """One claim of the paper as a measurable statement, and what we measured."""

    claim: str
    measure: str
    outcome: str
    verdict: str  # "holds", "does not hold", "cannot be tested here"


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


def bootstrap_median(values: Sequence[float], seed: int = 0) -> tuple[float, float, float]:
    """Median of ``values`` and its 95 % percentile-bootstrap interval (2000 resamples; the
    interval is the range itself for fewer than three values)."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if len(v) == 0:
        return (np.nan, np.nan, np.nan)
    med = float(np.median(v))
    if len(v) < 3:
        return (med, float(v.min()), float(v.max()))
    res = stats.bootstrap(
        (v,), np.median, n_resamples=2000, method="percentile", rng=np.random.default_rng(seed)
    )
    return (med, float(res.confidence_interval.low), float(res.confidence_interval.high))


def _fmt(med_ci: Sequence[float], digits: int = 3) -> str:
    med, lo, hi = med_ci
    return f"{med:.{digits}g} [{lo:.{digits}g}, {hi:.{digits}g}]"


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


def _near_limit(sim: Simulation, q_min: np.ndarray, q_max: np.ndarray) -> tuple[int, int, float]:
    """(joint, sample, margin in deg) of the closest approach to a joint limit."""
    margin = np.minimum(q_max - sim.q, sim.q - q_min)  # (N+1, n) rad, >= 0 inside
    n, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
    return int(j), int(n), float(np.rad2deg(margin[n, j]))


def _limit_episode(sim: Simulation, q_min: np.ndarray, q_max: np.ndarray) -> dict[str, float]:
    """Around the closest approach to a limit: its time and margin, how far the joint has
    moved back by t_f, the peak |q̈| of that joint within ±3 s against its median over the
    motion, and the time from that peak until |q̈| stays below twice the median."""
    j, n, margin = _near_limit(sim, q_min, q_max)
    t = sim.t
    acc = np.abs(sim.qdd[:, j])
    base = float(np.median(acc)) or 1e-12
    window = np.abs(t - t[n]) <= 3.0
    peak = int(np.flatnonzero(window)[np.argmax(acc[window])])
    calm = acc < 2 * base
    later = np.flatnonzero(~calm[peak:])
    settle = float(t[peak + later[-1]] - t[peak]) if len(later) else 0.0
    final_margin = float(np.rad2deg(min(q_max[j] - sim.q[-1, j], sim.q[-1, j] - q_min[j])))
    return {
        "joint": j + 1,
        "time": float(t[n]),
        "margin_deg": margin,
        "returned_deg": final_margin - margin,
        "abruptness": float(acc[peak] / base),
        "settle_s": settle,
    }


def _spearman(f: np.ndarray) -> float:
    if len(f) < 3:
        return np.nan
    return float(stats.spearmanr(f[:, 1], f[:, 2]).statistic)


def claims_table(
    rep_runs: Sequence[StoredRun],
    anytime: pd.DataFrame,
    per_seed: dict[int, dict[str, Simulation]],
    selected: dict[str, Selected],
    problem: TrajectoryProblem,
    summary: pd.DataFrame,
    mopso: str,
) -> list[Claim]:
    """The claims of Sect. 6, measured; see the module docstring."""
    q_min, q_max = problem.robot.q_min, problem.robot.q_max
    claims: list[Claim] = []

    # 1. Fig. 6: the minimum objective values decrease steadily over the iterations
    decrease: dict[int, list[float]] = {k: [] for k in range(3)}
    t90: dict[int, list[float]] = {k: [] for k in range(3)}
    for _, block in anytime.groupby("seed"):
        block = block.sort_values("n_eval")
        for k in range(3):
            v = block[f"min_f{k}"].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if len(v) < 2:
                continue
            total = v[0] - v[-1]
            decrease[k].append(total / abs(v[0]) if v[0] else np.nan)
            done = np.flatnonzero(v[0] - v >= 0.9 * total) if total > 0 else [len(v) - 1]
            t90[k].append(float(done[0]) / (len(v) - 1))
    dec = [bootstrap_median(decrease[k]) for k in range(3)]
    all_down = all(len(decrease[k]) and min(decrease[k]) > 0 for k in range(3))
    claims.append(
        Claim(
            "The minimum of each objective decreases steadily during the iterations (Fig. 6).",
            "Per seed: relative decrease of the archive's minimum f_k from the first flight with "
            "a feasible solution to the last, and the fraction of the run after which 90 % of "
            "that decrease was reached (median [95 % CI] over seeds). The archive keeps every "
            "evaluation, so its minima cannot increase; the question is whether they keep "
            "falling.",
            "; ".join(
                f"f{k + 1} falls by {_fmt(tuple(100 * v for v in dec[k]), 2)} %, 90 % of that "
                f"by {np.median(t90[k]) * 100:.0f} % of the run"
                for k in range(3)
            ),
            "holds" if all_down else "does not hold",
        )
    )

    # 2. Fig. 7: a trade-off between jerk (f2) and energy (f3) on the front
    rho = [_spearman(r.objectives()) for r in rep_runs]
    rho_ci = bootstrap_median(rho)
    negative = sum(1 for r in rho if np.isfinite(r) and r < 0)
    claims.append(
        Claim(
            "Lower energy cost always demands higher joint jerk: f2 and f3 trade off (Fig. 7).",
            "Spearman rank correlation of f2 and f3 over each seed's front (median [95 % CI]).",
            f"ρ = {_fmt(rho_ci, 2)}; negative in {negative} of {len(rho)} seeds",
            "holds" if np.isfinite(rho_ci[2]) and rho_ci[2] < 0 else "does not hold",
        )
    )

    # 3. S2 and S3 avoid the obstacle
    d_s = {
        name: bootstrap_median([float(s[name].clearance.min()) for s in per_seed.values()])
        for name in ("S2", "S3")
    }
    union = {name: float(sel.sim.clearance.min()) for name, sel in selected.items()}
    ok = all(v > 0 for v in union.values()) and all(d[1] > 0 for d in d_s.values())
    claims.append(
        Claim(
            "S2 and S3 avoid the obstacle (d_min = 0.0597 m and 0.0014 m).",
            "Minimum clearance over links and time of S2 and S3 of the union of seeds, and of "
            "each seed's own S2 and S3 (median [95 % CI]). Every stored solution is feasible, "
            "so d_min > 0 is guaranteed; the values show the margin.",
            f"union: S2 {union['S2']:.4f} m, S3 {union['S3']:.4f} m; per seed: S2 "
            f"{_fmt(d_s['S2'])} m, S3 {_fmt(d_s['S3'])} m",
            "holds" if ok else "does not hold",
        )
    )

    # 4. S3 approaches a joint limit (at 24 s) and the null-space term returns it
    episodes = {name: _limit_episode(sel.sim, q_min, q_max) for name, sel in selected.items()}
    near = {n: e for n, e in episodes.items() if e["margin_deg"] <= NEAR_LIMIT_DEG}
    seed_margins = [_near_limit(s["S3"], q_min, q_max)[2] for s in per_seed.values() if "S3" in s]
    frac = np.mean([m <= NEAR_LIMIT_DEG for m in seed_margins]) if seed_margins else np.nan
    text = "; ".join(
        f"{n}: joint {e['joint']} comes within {e['margin_deg']:.2f}° of its limit at "
        f"t = {e['time']:.1f} s and is {e['returned_deg']:.1f}° farther from it at t_f"
        for n, e in episodes.items()
    )
    returned = any(e["returned_deg"] > 1.0 for e in near.values())
    claims.append(
        Claim(
            "A selected solution (S3) approaches a joint limit (at 24 s) and the null-space term "
            "keeps it within the limits and returns it.",
            f"Closest approach of any joint to ±100° over the motion of S2 and S3 (union), "
            f"'approach' meaning within {NEAR_LIMIT_DEG:g}°; the share of seeds whose own S3 "
            "comes that close.",
            f"{text}; seeds whose S3 approaches a limit: {frac * 100:.0f} %",
            "holds" if near and returned else "does not hold",
        )
    )

    # 5. Fig. 12: joint velocities change abruptly near the limit and settle within ~2 s
    if near:
        name, e = min(near.items(), key=lambda kv: kv[1]["margin_deg"])
        abrupt = e["abruptness"] >= 5.0
        settled = e["settle_s"] <= 3.0
        claims.append(
            Claim(
                "Near the limit the joint velocity changes abruptly, then settles within about "
                "2 s (Fig. 12).",
                "For the joint closest to its limit: peak |q̈| within ±3 s of the closest "
                "approach against its median over the motion ('abrupt' ≥ 5×), and the time "
                "until |q̈| stays below twice that median ('settles' ≤ 3 s).",
                f"{name}, joint {e['joint']}: peak |q̈| {e['abruptness']:.1f}× the median, "
                f"settled after {e['settle_s']:.1f} s",
                "holds" if abrupt and settled else "does not hold",
            )
        )
    else:
        claims.append(
            Claim(
                "Near the limit the joint velocity changes abruptly, then settles within about "
                "2 s (Fig. 12).",
                "As above, for a solution that approaches a limit.",
                f"neither S2 nor S3 comes within {NEAR_LIMIT_DEG:g}° of a limit",
                "cannot be tested here",
            )
        )

    # 6. the extreme values of f2 and f3 on the front
    ratios: dict[str, list[float]] = {"f2": [], "f3": []}
    for r in rep_runs:
        f = r.objectives()
        if len(f) >= 2:
            for k, key in ((1, "f2"), (2, "f3")):
                if f[:, k].max() > 0:
                    ratios[key].append(float(f[:, k].min() / f[:, k].max()))
    r_ci = {k: bootstrap_median(v) for k, v in ratios.items()}
    same_order = all(
        np.isfinite(r_ci[k][0]) and 0.1 <= r_ci[k][0] / PAPER_RATIOS[k] <= 10 for k in ratios
    )
    claims.append(
        Claim(
            "The front spans f2^min = 0.06 % f2^max and f3^min = 13.41 % f3^max.",
            "min/max of f2 and of f3 over each seed's front (median [95 % CI]); 'holds' when "
            "within a factor 10 of the paper's ratios (absolute values cannot match a "
            "reconstructed arm).",
            f"f2: {_fmt(r_ci['f2'], 2)} (paper 0.00066); f3: {_fmt(r_ci['f3'], 2)} (paper 0.134)",
            "holds" if same_order else "does not hold",
        )
    )

    # 7. the paper's choice of optimiser, by the statistics of `bench report`
    verdicts, texts = [], []
    for ind, name in (("hv", "hypervolume"), ("igd_plus", "IGD+")):
        block = summary[summary.indicator == ind].set_index("algorithm")
        if mopso not in block.index:
            continue
        best = str(block["p_holm"].isna().idxmax()) if block["p_holm"].isna().any() else mopso
        p_mopso = float(block.loc[mopso, "p_holm"])
        medians = ", ".join(f"{a} {block.loc[a, 'median']:.4g}" for a in block.index)
        if best == mopso:
            texts.append(f"{name}: MOPSO has the best median ({medians})")
            verdicts.append(True)
        elif np.isfinite(p_mopso) and p_mopso < 0.05:
            texts.append(
                f"{name}: {best} is significantly better (Holm p = {p_mopso:.2g}; {medians})"
            )
            verdicts.append(False)
        else:
            texts.append(
                f"{name}: {best} has the better median, not significantly (Holm p = "
                f"{p_mopso:.2g}; {medians})"
            )
            verdicts.append(True)
    claims.append(
        Claim(
            "MOPSO suits this problem (the paper's choice; it compares with no other optimiser).",
            "Normalised hypervolume (higher is better) and IGD+ (lower is better) of each run's "
            "front against the union of all fronts, median over seeds, and the Holm-corrected "
            "Wilcoxon p-value against the best (as `bench report`); 'does not hold' when "
            "another optimiser is significantly better at the same budget in either.",
            "; ".join(texts),
            "holds" if verdicts and all(verdicts) else "does not hold",
        )
    )
    return claims


def reproduce(
    config: ReproductionConfig, progress: Callable[[str], None] | None = None
) -> Reproduction:
    """Run (or reuse) the study and measure everything the report shows."""
    say = progress or (lambda _m: None)
    start = time.perf_counter()
    exp = config.experiment()
    say(f"running (or reusing) {len(exp.algorithms)} algorithms x {config.seeds} seeds ...")
    results = run_experiment(exp, jobs=config.jobs, progress=progress is not None)
    runs = results.runs
    mopso_runs = [r for r in runs if r.config.algorithm.name == "mopso"]
    mopso = algorithm_label(mopso_runs[0])
    problem = plots.problem_of(mopso_runs[0])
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
    claims = claims_table(
        mopso_runs, anytime, per_seed, selected, problem, results.summary(), mopso
    )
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
    labels = plots.objective_labels(mopso_runs[0], 3)
    sims = {name: sel.sim for name, sel in rep.selected.items()}
    median = rep.results.best_median_runs().get(rep.mopso, mopso_runs[0])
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
        figs[f"fig9_arm_{name}"] = plots.arm_figure(problem, sel.x, f"{name}", sim=sel.sim)
    figs["anytime_hv"] = rep.results.plot_anytime()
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
    """The reproduction report as Markdown, images linked under ``image_dir``."""
    cfg = rep.config
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    machine = f"{cpu_model()}, {os.cpu_count()} cores"
    lines = [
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
        "## Fig. 6: minimum objective values during the iterations",
        "",
        f"![Fig. 6]({image_dir}/fig6_min_objectives.png)",
        "",
        "## Fig. 7: the Pareto front and the last swarm",
        "",
        "The run with the median hypervolume; red particles of the last flight avoid the "
        "obstacle, blue ones collide (they carry the penalty λ2 = 10 in f1), crosses are the "
        "front (the feasible non-dominated set of everything the run evaluated).",
        "",
        f"![Fig. 7]({image_dir}/fig7_front.png)",
        "",
        "## Table 2: S2 and S3",
        "",
        "S2 and S3 are the feasible non-dominated solutions with minimum f2 and minimum f3 of "
        f"the union of the {cfg.seeds} seeds' fronts (the seed each came from in brackets); the "
        "claims table uses each seed's own S2 and S3 and reports medians.",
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
        "## Claims of Sect. 6",
        "",
        "Intervals: 95 % percentile bootstrap of the median over seeds (2000 resamples).",
        "",
        "| claim | measured as | outcome | verdict |",
        "|---|---|---|---|",
    ]
    for c in rep.claims:
        lines.append(f"| {c.claim} | {c.measure} | {c.outcome} | **{c.verdict}** |")
    summary = rep.results.summary()
    hv = summary[summary.indicator.isin(["hv", "igd_plus"])]
    lines += [
        "",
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
    lines += [
        "",
        f"![hypervolume over evaluations]({image_dir}/anytime_hv.png)",
        "",
    ]
    return "\n".join(lines)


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
