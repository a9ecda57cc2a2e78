"""The qualitative claims of Liu et al. (2022), Sect. 6, as a table of small claim objects.

Each :class:`PaperClaim` is the paper's claim in words, how we measure it (in words for the
page, and as a small function of the runs, :class:`Evidence` → :class:`Measured`) and the
verdict rule over what was measured. :data:`CLAIMS` is the table, in the page's order;
:func:`assess` measures every claim and returns the rows the page prints (:class:`Claim`).
Intervals are 95 % percentile bootstraps of the median over seeds (:func:`bootstrap_median`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from benchmark.analysis.statistics import ALPHA
from benchmark.store import StoredRun
from problems.planning.problem import Simulation

__all__ = [
    "CLAIMS",
    "NEAR_LIMIT_DEG",
    "PAPER_RATIOS",
    "Claim",
    "Evidence",
    "Measured",
    "PaperClaim",
    "assess",
    "bootstrap_median",
]

#: f2^min / f2^max and f3^min / f3^max on the paper's front (Sect. 6)
PAPER_RATIOS = {"f2": 0.05 / 76.22, "f3": 2.79e4 / 2.08e5}
#: a joint "approaches" its limit when it comes this close (deg)
NEAR_LIMIT_DEG = 5.0

HOLDS, FAILS, UNTESTABLE = "holds", "does not hold", "cannot be tested here"


@dataclass(frozen=True)
class Evidence:
    """What the claims are measured on: the MOPSO's runs (one per seed) and what the study
    derived from them. Angles in rad, clearances in m."""

    runs: Sequence[StoredRun]
    #: the MOPSO's rows of ``Results.anytime()``: archive minima ``min_f0..2`` per seed and n_eval
    anytime: pd.DataFrame
    #: seed -> {"S2": simulation, "S3": simulation} of that seed's own S2 and S3
    per_seed: Mapping[int, Mapping[str, Simulation]]
    #: {"S2": simulation, "S3": simulation} of S2 and S3 of the union of the seeds' fronts
    selected: Mapping[str, Simulation]
    q_min: np.ndarray
    q_max: np.ndarray
    #: ``Results.summary()``: indicator statistics of every algorithm, as ``bench report``
    summary: pd.DataFrame
    #: the MOPSO's label in ``anytime`` and ``summary``
    mopso: str


@dataclass(frozen=True)
class Measured:
    """One claim's measurement: the outcome in words and the facts its verdict rule reads;
    ``facts=None`` when these runs cannot test the claim."""

    outcome: str
    facts: Mapping[str, Any] | None


@dataclass(frozen=True)
class PaperClaim:
    """A claim of the paper: its text, how it is measured (``method`` in words, ``measure`` as
    a function of the runs) and the verdict rule (``holds(facts)``). ``untested_method``
    replaces ``method`` on the page when the claim cannot be tested."""

    text: str
    method: str
    measure: Callable[[Evidence], Measured]
    holds: Callable[[Mapping[str, Any]], bool]
    untested_method: str | None = None

    def assess(self, evidence: Evidence) -> Claim:
        """Measure the claim on ``evidence`` and apply the verdict rule."""
        m = self.measure(evidence)
        if m.facts is None:
            return Claim(self.text, self.untested_method or self.method, m.outcome, UNTESTABLE)
        return Claim(self.text, self.method, m.outcome, HOLDS if self.holds(m.facts) else FAILS)


@dataclass(frozen=True)
class Claim:
    """One claim of the paper as a measurable statement, and what we measured."""

    claim: str
    measure: str
    outcome: str
    verdict: str  # "holds", "does not hold", "cannot be tested here"


def assess(evidence: Evidence, table: Sequence[PaperClaim] | None = None) -> list[Claim]:
    """Every claim of ``table`` (default :data:`CLAIMS`) measured on ``evidence``, in order."""
    return [c.assess(evidence) for c in (CLAIMS if table is None else table)]


# --- statistics -------------------------------------------------------------------------------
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


def _spearman(f: np.ndarray) -> float:
    if len(f) < 3:
        return np.nan
    return float(stats.spearmanr(f[:, 1], f[:, 2]).statistic)


# --- joint-limit episodes ---------------------------------------------------------------------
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


def _episodes(ev: Evidence) -> dict[str, dict[str, float]]:
    """The joint-limit episode of S2 and S3 of the union."""
    return {name: _limit_episode(sim, ev.q_min, ev.q_max) for name, sim in ev.selected.items()}


def _near(episodes: Mapping[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """The episodes that come within :data:`NEAR_LIMIT_DEG` of a limit."""
    return {n: e for n, e in episodes.items() if e["margin_deg"] <= NEAR_LIMIT_DEG}


# --- the measurements, one per claim ----------------------------------------------------------
def _steady_decrease(ev: Evidence) -> Measured:
    """Fig. 6: per seed, the relative fall of each archive minimum and when 90 % of it came."""
    decrease: dict[int, list[float]] = {k: [] for k in range(3)}
    t90: dict[int, list[float]] = {k: [] for k in range(3)}
    for _, block in ev.anytime.groupby("seed"):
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
    outcome = "; ".join(
        f"f{k + 1} falls by {_fmt(tuple(100 * v for v in dec[k]), 2)} %, 90 % of that "
        f"by {np.median(t90[k]) * 100:.0f} % of the run"
        for k in range(3)
    )
    return Measured(outcome, {"decreases": decrease})


def _trade_off(ev: Evidence) -> Measured:
    """Fig. 7: Spearman's ρ of f2 and f3 over each seed's front."""
    rho = [_spearman(r.objectives()) for r in ev.runs]
    rho_ci = bootstrap_median(rho)
    negative = sum(1 for r in rho if np.isfinite(r) and r < 0)
    return Measured(
        f"ρ = {_fmt(rho_ci, 2)}; negative in {negative} of {len(rho)} seeds", {"rho_ci": rho_ci}
    )


def _clearance(ev: Evidence) -> Measured:
    """d_min of S2 and S3, of the union and per seed."""
    d_s = {
        name: bootstrap_median([float(s[name].clearance.min()) for s in ev.per_seed.values()])
        for name in ("S2", "S3")
    }
    union = {name: float(sim.clearance.min()) for name, sim in ev.selected.items()}
    outcome = (
        f"union: S2 {union['S2']:.4f} m, S3 {union['S3']:.4f} m; per seed: S2 "
        f"{_fmt(d_s['S2'])} m, S3 {_fmt(d_s['S3'])} m"
    )
    return Measured(outcome, {"union": union, "per_seed_low": [d[1] for d in d_s.values()]})


def _limit_approach(ev: Evidence) -> Measured:
    """The closest approach to a joint limit of S2 and S3, and the share of seeds whose S3
    comes within :data:`NEAR_LIMIT_DEG`."""
    episodes = _episodes(ev)
    seed_margins = [
        _near_limit(s["S3"], ev.q_min, ev.q_max)[2] for s in ev.per_seed.values() if "S3" in s
    ]
    frac = np.mean([m <= NEAR_LIMIT_DEG for m in seed_margins]) if seed_margins else np.nan
    text = "; ".join(
        f"{n}: joint {e['joint']} comes within {e['margin_deg']:.2f}° of its limit at "
        f"t = {e['time']:.1f} s and is {e['returned_deg']:.1f}° farther from it at t_f"
        for n, e in episodes.items()
    )
    returned = [e["returned_deg"] for e in _near(episodes).values()]
    return Measured(
        f"{text}; seeds whose S3 approaches a limit: {frac * 100:.0f} %", {"returned": returned}
    )


def _settling(ev: Evidence) -> Measured:
    """Fig. 12: for the solution closest to a limit, how abrupt |q̈| is there and how soon it
    settles; untestable when neither S2 nor S3 approaches a limit."""
    near = _near(_episodes(ev))
    if not near:
        return Measured(f"neither S2 nor S3 comes within {NEAR_LIMIT_DEG:g}° of a limit", None)
    name, e = min(near.items(), key=lambda kv: kv[1]["margin_deg"])
    outcome = (
        f"{name}, joint {e['joint']}: peak |q̈| {e['abruptness']:.1f}× the median, "
        f"settled after {e['settle_s']:.1f} s"
    )
    return Measured(outcome, {"abruptness": e["abruptness"], "settle_s": e["settle_s"]})


def _extremes(ev: Evidence) -> Measured:
    """min/max of f2 and of f3 over each seed's front, against the paper's ratios."""
    ratios: dict[str, list[float]] = {"f2": [], "f3": []}
    for r in ev.runs:
        f = r.objectives()
        if len(f) >= 2:
            for k, key in ((1, "f2"), (2, "f3")):
                if f[:, k].max() > 0:
                    ratios[key].append(float(f[:, k].min() / f[:, k].max()))
    r_ci = {k: bootstrap_median(v) for k, v in ratios.items()}
    outcome = f"f2: {_fmt(r_ci['f2'], 2)} (paper 0.00066); f3: {_fmt(r_ci['f3'], 2)} (paper 0.134)"
    return Measured(outcome, {"vs_paper": [r_ci[k][0] / PAPER_RATIOS[k] for k in ratios]})


def _optimiser_choice(ev: Evidence) -> Measured:
    """Hypervolume and IGD+ of the MOPSO against the best algorithm, as ``bench report``."""
    texts, p_against_best = [], []
    for ind, name in (("hv", "hypervolume"), ("igd_plus", "IGD+")):
        block = ev.summary[ev.summary.indicator == ind].set_index("algorithm")
        if ev.mopso not in block.index:
            continue
        na = block["p_holm"].isna()
        best = str(na.idxmax()) if na.any() else ev.mopso
        p_mopso = float(block.loc[ev.mopso, "p_holm"])
        medians = ", ".join(f"{a} {block.loc[a, 'median']:.4g}" for a in block.index)
        if best == ev.mopso:
            texts.append(f"{name}: MOPSO has the best median ({medians})")
            p_against_best.append(np.nan)
        elif np.isfinite(p_mopso) and p_mopso < 0.05:
            texts.append(
                f"{name}: {best} is significantly better (Holm p = {p_mopso:.2g}; {medians})"
            )
            p_against_best.append(p_mopso)
        else:
            texts.append(
                f"{name}: {best} has the better median, not significantly (Holm p = "
                f"{p_mopso:.2g}; {medians})"
            )
            p_against_best.append(p_mopso)
    return Measured("; ".join(texts), {"p_against_best": p_against_best})


def _significant(p: float) -> bool:
    return bool(np.isfinite(p) and p < ALPHA)


#: The claims of Sect. 6, in the page's order.
CLAIMS: tuple[PaperClaim, ...] = (
    PaperClaim(
        "The minimum of each objective decreases steadily during the iterations (Fig. 6).",
        "Per seed: relative decrease of the archive's minimum f_k from the first flight with "
        "a feasible solution to the last, and the fraction of the run after which 90 % of "
        "that decrease was reached (median [95 % CI] over seeds). The archive keeps every "
        "evaluation, so its minima cannot increase; the question is whether they keep "
        "falling.",
        _steady_decrease,
        # every seed's minimum of every objective fell
        lambda m: all(len(d) and min(d) > 0 for d in m["decreases"].values()),
    ),
    PaperClaim(
        "Lower energy cost always demands higher joint jerk: f2 and f3 trade off (Fig. 7).",
        "Spearman rank correlation of f2 and f3 over each seed's front (median [95 % CI]).",
        _trade_off,
        # the whole interval of ρ is negative
        lambda m: bool(np.isfinite(m["rho_ci"][2]) and m["rho_ci"][2] < 0),
    ),
    PaperClaim(
        "S2 and S3 avoid the obstacle (d_min = 0.0597 m and 0.0014 m).",
        "Minimum clearance over links and time of S2 and S3 of the union of seeds, and of "
        "each seed's own S2 and S3 (median [95 % CI]). Every stored solution is feasible, "
        "so d_min > 0 is guaranteed; the values show the margin.",
        _clearance,
        # clear in the union, and the per-seed intervals lie above 0
        lambda m: all(v > 0 for v in m["union"].values()) and all(v > 0 for v in m["per_seed_low"]),
    ),
    PaperClaim(
        "A selected solution (S3) approaches a joint limit (at 24 s) and the null-space term "
        "keeps it within the limits and returns it.",
        f"Closest approach of any joint to ±100° over the motion of S2 and S3 (union), "
        f"'approach' meaning within {NEAR_LIMIT_DEG:g}°; the share of seeds whose own S3 "
        "comes that close.",
        _limit_approach,
        # some solution approaches a limit and ends more than 1° farther from it
        lambda m: bool(m["returned"]) and any(r > 1.0 for r in m["returned"]),
    ),
    PaperClaim(
        "Near the limit the joint velocity changes abruptly, then settles within about 2 s "
        "(Fig. 12).",
        "For the joint closest to its limit: peak |q̈| within ±3 s of the closest "
        "approach against its median over the motion ('abrupt' ≥ 5×), and the time "
        "until |q̈| stays below twice that median ('settles' ≤ 3 s).",
        _settling,
        lambda m: m["abruptness"] >= 5.0 and m["settle_s"] <= 3.0,
        untested_method="As above, for a solution that approaches a limit.",
    ),
    PaperClaim(
        "The front spans f2^min = 0.06 % f2^max and f3^min = 13.41 % f3^max.",
        "min/max of f2 and of f3 over each seed's front (median [95 % CI]); 'holds' when "
        "within a factor 10 of the paper's ratios (absolute values cannot match a "
        "reconstructed arm).",
        _extremes,
        lambda m: all(np.isfinite(r) and 0.1 <= r <= 10 for r in m["vs_paper"]),
    ),
    PaperClaim(
        "MOPSO suits this problem (the paper's choice; it compares with no other optimiser).",
        "Normalised hypervolume (higher is better) and IGD+ (lower is better) of each run's "
        "front against the union of all fronts, median over seeds, and the Holm-corrected "
        "Wilcoxon p-value against the best (as `bench report`); 'does not hold' when "
        "another optimiser is significantly better at the same budget in either.",
        _optimiser_choice,
        # measured in at least one indicator, and no rival significantly better in any
        lambda m: bool(m["p_against_best"]) and not any(map(_significant, m["p_against_best"])),
    ),
)
