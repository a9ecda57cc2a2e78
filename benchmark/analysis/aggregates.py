"""Aggregates of runtimes across problems: ECDFs, ERT, the area under the ECDF with a
bootstrap interval, fixed-budget tables and feasibility curves (docs/runtimes.md).

Every function takes long tables (one row per run and target, or per run) and returns one:

* the **runtimes** table of :func:`benchmark.analysis.runtimes.runtimes_table`: ``problem``,
  ``algorithm``, ``seed``, ``target``, ``evaluations`` (``inf``: not reached), ``seconds``,
  ``length`` (evaluations the run made), ``budget`` (its configured budget), ``resolution``,
  and optionally ``first_generation`` (the evaluations of the run's first generation: its
  optimiser's population size), where the area under the ECDF starts;
* a **groups** table (``Results.problem_groups()``): one row per ``problem`` with the columns
  an aggregate can be split ``by`` (``suite``, ``arm``, ``family``, ``tier``...).

An ECDF here is over (instance × target × seed) triples of one algorithm: the fraction of
triples whose runtime is at most x. Runs that raised count as triples that reach nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pandas as pd

__all__ = [
    "AXES",
    "auc_difference_table",
    "auc_table",
    "ecdf_table",
    "ert_table",
    "feasibility_at",
    "feasibility_table",
    "fixed_budget_table",
    "fixed_time_table",
    "grouped",
    "simulated_runtimes",
]

#: the runtime axes: evaluation counts or seconds since the optimiser started
AXES = ("evaluations", "seconds")
#: bootstrap draws of the AUC interval and its default seed and confidence
N_BOOT = 1000
BOOT_SEED = 20260
CONFIDENCE = 0.95


def grouped(frame: pd.DataFrame, groups: pd.DataFrame | None, by: str | None) -> pd.DataFrame:
    """``frame`` with a column ``by`` holding each row's group (from ``groups``, by problem;
    ``"problem"`` groups by problem itself); ``by=None`` returns ``frame`` unchanged.
    ``ValueError`` for a column ``groups`` does not have."""
    if by is None or by == "problem":
        return frame
    if groups is None or by not in groups.columns:
        valid = [
            "problem",
            *(c for c in (groups.columns if groups is not None else []) if c != "problem"),
        ]
        raise ValueError(f"by={by!r} is not a problem group; use one of {', '.join(valid)} or None")
    labels = groups.set_index("problem")[by]
    out = frame.copy()
    out[by] = out["problem"].map(labels).fillna("").astype(str)
    return out


def _keys(by: str | None) -> list[str]:
    return ([by] if by is not None else []) + ["algorithm"]


def ecdf_table(
    runtimes: pd.DataFrame,
    groups: pd.DataFrame | None = None,
    by: str | None = None,
    axis: str = "evaluations",
) -> pd.DataFrame:
    """The runtime ECDF of every algorithm (per group ``by``): one row per distinct runtime
    ``x`` on ``axis`` (evaluations or seconds) at which the ECDF steps, with ``fraction``
    (of the group's triples reached by ``x``, in [0, 1]) and ``triples`` (the denominator).
    Columns: [``by``], ``algorithm``, ``x``, ``fraction``, ``triples``; an algorithm that
    reaches no target has one row with ``x`` NaN and fraction 0. Triples with an unknown
    runtime in seconds (older runs) count as not reached on the seconds axis."""
    if axis not in AXES:
        raise ValueError(f"axis={axis!r}; use one of {', '.join(AXES)}")
    frame = grouped(runtimes, groups, by)
    rows = []
    for key, block in frame.groupby(_keys(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        values = block[axis].to_numpy(dtype=float)
        n = len(values)
        finite = np.sort(values[np.isfinite(values)])
        xs, counts = np.unique(finite, return_counts=True)
        for x, c in zip(xs, np.cumsum(counts), strict=True):
            rows.append((*key, float(x), c / n, n))
        if not len(xs):  # reaches nothing: one row that says so
            rows.append((*key, math.nan, 0.0, n))
    return pd.DataFrame(rows, columns=[*_keys(by), "x", "fraction", "triples"])


def ert_table(runtimes: pd.DataFrame) -> pd.DataFrame:
    """COCO's expected running time per (problem, algorithm, target)::

        ERT = (Σ over successful runs of their runtime + Σ over the others of their
               length) / (number of successful runs)

    (``inf`` when no run succeeded) — the expected evaluations of an algorithm restarted
    independently until it succeeds. Columns: ``problem``, ``algorithm``, ``target``,
    ``ert``, ``successes``, ``runs``."""
    frame = runtimes.assign(
        success=np.isfinite(runtimes["evaluations"]),
        spent=np.where(
            np.isfinite(runtimes["evaluations"]), runtimes["evaluations"], runtimes["length"]
        ),
    )
    agg = (
        frame.groupby(["problem", "algorithm", "target"], sort=True)
        .agg(spent=("spent", "sum"), successes=("success", "sum"), runs=("success", "size"))
        .reset_index()
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        agg["ert"] = np.where(agg["successes"] > 0, agg["spent"] / agg["successes"], math.inf)
    agg = agg.sort_values(["problem", "algorithm", "target"], ascending=[True, True, False])
    return agg[["problem", "algorithm", "target", "ert", "successes", "runs"]].reset_index(
        drop=True
    )


def simulated_runtimes(
    runtimes: np.ndarray, lengths: np.ndarray, n: int, rng: np.random.Generator
) -> np.ndarray:
    """``n`` runtimes of COCO's simulated restarts from one (problem, algorithm, target):
    each draws runs uniformly with replacement from the given ones (``runtimes`` (r,), ``inf``
    where unsuccessful; ``lengths`` (r,)) until a successful one, and costs the lengths of the
    unsuccessful draws plus the successful one's runtime; ``inf`` for all when no run
    succeeded. Their mean estimates :func:`ert_table`'s ERT."""
    runtimes = np.asarray(runtimes, dtype=float)
    lengths = np.asarray(lengths, dtype=float)
    ok = np.isfinite(runtimes)
    if not ok.any():
        return np.full(n, math.inf)
    p = ok.mean()
    # the unsuccessful draws before the first success: geometric; each one a uniform failure
    fails = rng.geometric(p, size=n) - 1
    failed_lengths = lengths[~ok]
    spent = np.zeros(n)
    if len(failed_lengths):
        total = int(fails.sum())
        picks = failed_lengths[rng.integers(0, len(failed_lengths), total)]
        owner = np.repeat(np.arange(n), fails)
        np.add.at(spent, owner, picks)
    success = runtimes[ok][rng.integers(0, int(ok.sum()), n)]
    return spent + success


def _auc_values(values: np.ndarray, budget: float, start: float = 1.0) -> np.ndarray:
    """Per triple its share of the normalised area over log10 evaluations from ``start`` to
    ``budget``: 1 − (log10 max(r, start) − log10 start)/(log10 budget − log10 start) for a
    runtime r ≤ budget, else 0 (a target reached within the first generation counts as
    reached at its end: a generation's evaluations finish together)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        width = math.log10(budget) - math.log10(start)
        share = 1.0 - (np.log10(np.maximum(values, start)) - math.log10(start)) / width
    return np.where(np.isfinite(values) & (values <= budget), share, 0.0)


def _check_bootstrap(n_boot: int, confidence: float) -> None:
    if not 0 < confidence < 1:
        raise ValueError(f"confidence={confidence!r}; give a level in (0, 1), e.g. 0.95")
    if n_boot < 1:
        raise ValueError(f"n_boot={n_boot!r}; give at least one bootstrap draw (default 1000)")


def auc_table(
    runtimes: pd.DataFrame,
    groups: pd.DataFrame | None = None,
    by: str | None = None,
    *,
    n_boot: int = N_BOOT,
    seed: int = BOOT_SEED,
    confidence: float = CONFIDENCE,
) -> pd.DataFrame:
    """The normalised area under each evaluations-ECDF of :func:`ecdf_table`, over log10
    evaluations from the group's first generation ``P`` (the smallest ``first_generation`` of
    its runs, 1 for a table without that column) to its budget ``B`` (the largest configured
    budget of its runs): ``auc = ∫_{log10 P}^{log10 B} ECDF(10^u) du / (log10 B − log10 P)``
    in [0, 1] (1: every target by the end of the first generation; 0: none within the
    budget). Starting at 1 evaluation instead would give the part of the axis no generational
    optimiser can use (half of it for P = 100, B = 10,000) to whoever reaches the easiest
    targets first. With it, its bootstrap percentile interval
    over instances: ``n_boot`` resamples of the group's problems with replacement, drawn by
    ``numpy.random.default_rng(seed)`` — the same draws for every algorithm of a group
    (paired). Columns: [``by``], ``algorithm``, ``auc``, ``low``, ``high``, ``instances``,
    ``triples``, ``budget``, ``start`` (P), ``n_boot``, ``seed``, ``confidence``."""
    _check_bootstrap(n_boot, confidence)
    frame = grouped(runtimes, groups, by)
    # one axis for every algorithm of a group: from the group's smallest first generation
    if "first_generation" in frame:
        starts = frame.groupby(by)["first_generation"] if by else frame["first_generation"]
        frame = frame.assign(_start=starts.transform("min") if by else starts.min())
    else:
        frame = frame.assign(_start=1.0)
    rows = []
    for key, block in frame.groupby(_keys(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        budget = float(block["budget"].max())
        start = float(block["_start"].iloc[0])
        start = max(start, 1.0) if math.isfinite(start) else 1.0
        if not budget > start:
            rows.append(
                (
                    *key,
                    math.nan,
                    math.nan,
                    math.nan,
                    0,
                    len(block),
                    budget,
                    start,
                    n_boot,
                    seed,
                    confidence,
                )
            )
            continue
        share = _auc_values(block["evaluations"].to_numpy(dtype=float), budget, start)
        per = pd.DataFrame({"problem": block["problem"].to_numpy(), "share": share})
        sums = per.groupby("problem", sort=True)["share"].agg(["sum", "size"])
        s, c = sums["sum"].to_numpy(), sums["size"].to_numpy(dtype=float)
        rng = np.random.default_rng(seed)
        draws = rng.integers(0, len(s), size=(n_boot, len(s)))
        boot = s[draws].sum(axis=1) / c[draws].sum(axis=1)
        tail = (1 - confidence) / 2
        low, high = np.quantile(boot, [tail, 1 - tail])
        rows.append(
            (*key, float(s.sum() / c.sum()), float(low), float(high), len(s), len(block),
             budget, start, n_boot, seed, confidence)
        )  # fmt: skip
    columns = [*_keys(by), "auc", "low", "high", "instances", "triples", "budget", "start"]
    return pd.DataFrame(rows, columns=[*columns, "n_boot", "seed", "confidence"])


def auc_difference_table(
    runtimes: pd.DataFrame,
    groups: pd.DataFrame | None = None,
    strata: Sequence[str] = ("family", "tier"),
    *,
    n_boot: int = N_BOOT,
    seed: int = BOOT_SEED,
    confidence: float = CONFIDENCE,
) -> pd.DataFrame:
    """The difference of the areas under the evaluations-ECDFs of every pair of algorithms,
    with a bootstrap interval of the *difference*: is one ahead of the other, and how sure?

    One axis for all (from the smallest ``first_generation`` to the largest budget of the
    table; see :func:`auc_table`). Each of the ``n_boot`` draws of
    ``numpy.random.default_rng(seed)`` resamples the instances with replacement **within
    each stratum** (the problems sharing the values of the ``groups`` columns ``strata``
    that exist; one stratum without any), so every draw keeps the design's mix of families
    and tiers, and uses the same instances for every algorithm (paired); the interval is
    the percentile one of ``auc_a − auc_b`` over the draws. Every algorithm must have run
    every problem (``ValueError`` otherwise). One row per pair, the larger area first:
    ``algorithm``, ``other``, ``difference`` (≥ 0), ``low``, ``high``, ``separated`` (the
    interval excludes 0), ``instances``, ``strata`` (how many), ``n_boot``, ``seed``,
    ``confidence``."""
    _check_bootstrap(n_boot, confidence)
    budget = float(runtimes["budget"].max())
    start = 1.0
    if "first_generation" in runtimes and runtimes["first_generation"].notna().any():
        start = max(1.0, float(runtimes["first_generation"].min()))
    if not budget > start:
        raise ValueError(f"budget {budget:g} is not beyond the first generation ({start:g})")
    share = _auc_values(runtimes["evaluations"].to_numpy(dtype=float), budget, start)
    per = pd.DataFrame({"problem": runtimes["problem"], "algorithm": runtimes["algorithm"],
                        "share": share})  # fmt: skip
    sums = per.groupby(["problem", "algorithm"])["share"].agg(["sum", "size"]).unstack()
    if sums.isna().any().any():
        missing = sorted(sums.columns[sums.isna().any()].get_level_values(1).unique())
        raise ValueError(
            f"algorithm(s) {', '.join(map(str, missing))} did not run every problem; the "
            "differences need each algorithm on each problem"
        )
    total, count = sums["sum"].to_numpy(dtype=float), sums["size"].to_numpy(dtype=float)
    names = [str(a) for a in sums["sum"].columns]
    problems = list(sums.index)
    columns = [c for c in strata if groups is not None and c in groups.columns]
    if columns and groups is not None:
        labels = groups.set_index("problem")[columns].astype(str).agg("/".join, axis=1)
        stratum = np.asarray([labels.get(p, "") for p in problems])
    else:
        stratum = np.full(len(problems), "")
    rng = np.random.default_rng(seed)
    members = [np.flatnonzero(stratum == s) for s in sorted(set(stratum))]
    draws = np.concatenate(
        [m[rng.integers(0, len(m), size=(n_boot, len(m)))] for m in members], axis=1
    )  # (n_boot, problems): each stratum resampled within itself
    auc = total.sum(axis=0) / count.sum(axis=0)
    boot = total[draws].sum(axis=1) / count[draws].sum(axis=1)  # (n_boot, algorithms)
    tail = (1 - confidence) / 2
    rows = []
    order = np.argsort(-auc, kind="stable")
    for i, a in enumerate(order):
        for b in order[i + 1 :]:
            low, high = np.quantile(boot[:, a] - boot[:, b], [tail, 1 - tail])
            rows.append((names[a], names[b], float(auc[a] - auc[b]), float(low), float(high),
                         bool(low > 0 or high < 0), len(problems), len(members), n_boot, seed,
                         confidence))  # fmt: skip
    return pd.DataFrame(
        rows,
        columns=["algorithm", "other", "difference", "low", "high", "separated", "instances",
                 "strata", "n_boot", "seed", "confidence"],
    )  # fmt: skip


def fixed_budget_table(gaps: pd.DataFrame) -> pd.DataFrame:
    """Per (problem, algorithm, budget): the gap's ``median``, ``q25``, ``q75`` and ``iqr``
    over the runs (``n``), and the ``resolution`` of the data ("log", "checkpoints" or
    "mixed"). ``gaps`` has one row per (run, budget): problem, algorithm, seed, budget, gap,
    resolution."""
    return _gap_quantiles(gaps, "budget", int)


def fixed_time_table(gaps: pd.DataFrame) -> pd.DataFrame:
    """Per (problem, algorithm, seconds): as :func:`fixed_budget_table`, plus
    ``evaluations``, the median count of evaluations the runs had finished by then. ``gaps``
    has one row per (run, seconds): problem, algorithm, seed, seconds, gap, evaluations,
    resolution."""
    table = _gap_quantiles(gaps, "seconds", float)
    evals = gaps.groupby(["problem", "algorithm", "seconds"], sort=True)["evaluations"].median()
    return table.assign(evaluations=evals.to_numpy(dtype=float))


def _gap_quantiles(gaps: pd.DataFrame, at: str, kind: Callable[[Any], Any]) -> pd.DataFrame:
    rows = []
    for (problem, algorithm, where), block in gaps.groupby(["problem", "algorithm", at], sort=True):
        g = block["gap"].to_numpy(dtype=float)
        q25, med, q75 = np.quantile(g, [0.25, 0.5, 0.75])
        res = sorted(set(block["resolution"]))
        rows.append(
            (problem, algorithm, kind(where), len(g), med, q25, q75, q75 - q25,
             res[0] if len(res) == 1 else "mixed")
        )  # fmt: skip
    return pd.DataFrame(
        rows,
        columns=["problem", "algorithm", at, "n", "median", "q25", "q75", "iqr", "resolution"],
    )


def feasibility_table(
    first: pd.DataFrame, groups: pd.DataFrame | None = None, by: str | None = None
) -> pd.DataFrame:
    """The feasibility curve of every algorithm (per group ``by``): the fraction of its runs
    with a feasible point by evaluation ``x``, one row per distinct first-feasible
    evaluation. ``first`` has one row per run: problem, algorithm, seed, first_feasible
    (``inf`` when none). Columns: [``by``], ``algorithm``, ``x``, ``fraction``, ``runs``."""
    frame = grouped(first, groups, by)
    rows = []
    for key, block in frame.groupby(_keys(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        values = block["first_feasible"].to_numpy(dtype=float)
        xs, counts = np.unique(values[np.isfinite(values)], return_counts=True)
        for x, c in zip(xs, np.cumsum(counts), strict=True):
            rows.append((*key, float(x), c / len(values), len(values)))
        if not len(xs):  # no run is ever feasible: one row that says so
            rows.append((*key, math.nan, 0.0, len(values)))
    return pd.DataFrame(rows, columns=[*_keys(by), "x", "fraction", "runs"])


def feasibility_at(first: pd.DataFrame, budgets: Sequence[int]) -> pd.DataFrame:
    """Per (problem, algorithm, budget): ``fraction`` of the runs (``runs``) with a feasible
    point within ``budget`` evaluations."""
    rows = []
    for (problem, algorithm), block in first.groupby(["problem", "algorithm"], sort=True):
        values = block["first_feasible"].to_numpy(dtype=float)
        for b in budgets:
            rows.append((problem, algorithm, int(b), float((values <= b).mean()), len(values)))
    return pd.DataFrame(rows, columns=["problem", "algorithm", "budget", "fraction", "runs"])


def default_budgets(budget: int) -> list[int]:
    """The fixed budgets read by default: ``budget`` and its tenth, hundredth and thousandth
    (those of at least one evaluation)."""
    return sorted({max(1, round(budget / 10**k)) for k in range(4) if budget / 10**k >= 1})


def first_generation(runtimes: pd.DataFrame) -> float:
    """The smallest first generation of the runs of a runtimes table (their optimisers'
    population; 1 for none): where the evaluation axis of the ECDFs and their areas start."""
    values = runtimes["first_generation"].dropna()
    return max(1.0, float(values.min())) if len(values) else 1.0


def group_columns(groups: pd.DataFrame) -> list[str]:
    """The columns of a problem-groups table worth splitting by: ``suite`` and every tag
    with more than one value."""
    return [c for c in groups.columns[1:] if groups[c].nunique() > 1]
