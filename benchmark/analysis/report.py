"""``bench report``: indicators and statistics computed from the stored fronts (spec §8).

Per problem configuration of an experiment:

* reference set: the problem's analytic Pareto front when it has one (ZDT/DTLZ), otherwise the
  non-dominated union of every run's feasible front in the experiment; which one is recorded;
* normalisation by the reference set's ideal and nadir points;
* indicators per run: ``hv`` (exact, moocore, reference point 1.1 in every objective),
  ``rel_hv`` = hv / hv(reference set), ``gspread`` (generalised spread Δ*; Deb's Δ for two
  objectives; not Pareto compliant), ``igd_plus``. A run with no feasible point gets hv = 0,
  rel_hv = 0, igd_plus = inf and gspread = NaN.

Statistics per (problem, indicator): median, IQR, mean, std per algorithm; against the
algorithm with the best median, the two-sided Wilcoxon rank-sum (Mann–Whitney U) p-value with
Holm's correction over the other algorithms, and the Vargha–Delaney A12 = P(algorithm better
than the best) + ½ P(tie); and the Friedman average rank of each algorithm over the seeds all
algorithms share (rank 1 = best).
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from moocore import is_nondominated
from scipy import stats

import problems

from ..store import RunStore, StoredRun, format_label
from .indicators import generalized_spread, hypervolume, igd_plus, normalize, spread

INDICATORS = ("hv", "rel_hv", "gspread", "igd_plus")
HIGHER_IS_BETTER = {"hv": True, "rel_hv": True, "gspread": False, "igd_plus": False}
REF_POINT = 1.1


@dataclass(frozen=True)
class ReferenceSet:
    problem: str
    kind: str  # "analytic" or "union"
    points: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray


def _label_of(part: dict[str, Any], skip: tuple[str, ...] = ()) -> str:
    if "label" in part:
        return str(part["label"])
    # records written before labels were stored: name plus the user's options
    opts = {k: v for k, v in part.get("options", {}).items() if k not in skip}
    return format_label(str(part["name"]), opts)


def problem_label(run: StoredRun) -> str:
    """Problem name plus the resolved settings that differ from its defaults."""
    return _label_of(run.config["problem"])


def _analytic_front(run: StoredRun) -> np.ndarray | None:
    cfg = run.config["problem"]
    if problems.describe(cfg["name"]).family == "robot":
        return None
    problem = problems.get_problem(cfg["name"], **cfg["options"])
    try:
        front = problem.pareto_front()
    except Exception:
        return None
    return None if front is None else np.atleast_2d(np.asarray(front, dtype=float))


def reference_set(label: str, runs: list[StoredRun]) -> ReferenceSet:
    front = _analytic_front(runs[0])
    kind = "analytic"
    if front is None:
        kind = "union"
        parts = [r.objectives() for r in runs if len(r.front)]
        if not parts:
            m = len([c for c in runs[0].front.columns if c.startswith("f")])
            return ReferenceSet(label, kind, np.empty((0, m)), np.zeros(m), np.ones(m))
        allf = np.unique(np.vstack(parts), axis=0)
        front = allf[is_nondominated(allf)]
    return ReferenceSet(label, kind, front, front.min(axis=0), front.max(axis=0))


def run_indicators(f: np.ndarray, ref: ReferenceSet) -> dict[str, float]:
    m = ref.points.shape[1]
    if len(f) == 0 or len(ref.points) == 0:
        return {"hv": 0.0, "rel_hv": 0.0, "gspread": float("nan"), "igd_plus": float("inf")}
    fn = normalize(f, ref.ideal, ref.nadir)
    rn = normalize(ref.points, ref.ideal, ref.nadir)
    point = np.full(m, REF_POINT)
    hv = hypervolume(fn, point)
    hv_ref = hypervolume(rn, point)
    gs = spread(fn, rn) if m == 2 else generalized_spread(fn, rn)
    return {
        "hv": hv,
        "rel_hv": hv / hv_ref if hv_ref > 0 else float("nan"),
        "gspread": gs,
        "igd_plus": igd_plus(fn, rn),
    }


def tidy_table(runs: list[StoredRun]) -> tuple[pd.DataFrame, dict[str, ReferenceSet]]:
    """Columns problem, algorithm, seed, indicator, value (one row per run and indicator)."""
    groups: dict[str, list[StoredRun]] = {}
    for run in runs:
        groups.setdefault(problem_label(run), []).append(run)
    rows = []
    refs = {}
    for label, members in sorted(groups.items()):
        ref = reference_set(label, members)
        refs[label] = ref
        for run in members:
            values = run_indicators(run.objectives(), ref)
            alg = algorithm_label(run)
            seed = int(run.config["seed"]["index"])
            rows += [(label, alg, seed, name, values[name]) for name in INDICATORS]
    table = pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])
    table = table.sort_values(
        ["problem", "algorithm", "seed", "indicator"], kind="stable"
    ).reset_index(drop=True)
    return table, refs


def algorithm_label(run: StoredRun) -> str:
    """Algorithm name plus the resolved options (but pop_size) that differ from its defaults."""
    return _label_of(run.config["algorithm"], skip=("pop_size",))


def a12(x: np.ndarray, y: np.ndarray, higher_is_better: bool) -> float:
    """Vargha–Delaney A12: P(x better than y) + ½ P(tie) over all pairs."""
    x, y = np.asarray(x, dtype=float)[:, None], np.asarray(y, dtype=float)[None, :]
    # comparisons, not differences, so that inf against inf is a tie
    better = (x > y) if higher_is_better else (x < y)
    return float(better.mean() + 0.5 * (x == y).mean())


def holm(pvalues: list[float]) -> list[float]:
    """Holm's step-down adjusted p-values, in the input order."""
    p = np.asarray(pvalues, dtype=float)
    order = np.argsort(p)
    adjusted = np.empty_like(p)
    running = 0.0
    for rank, idx in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[idx]))
        adjusted[idx] = running
    return adjusted.tolist()


def summary_table(tidy: pd.DataFrame) -> pd.DataFrame:
    """Per problem, indicator and algorithm: median, iqr, mean, std, best (the reference
    algorithm), p_holm and a12 against it, and the Friedman average rank."""
    rows = []
    for (problem, indicator), block in tidy.groupby(["problem", "indicator"], sort=True):
        higher = HIGHER_IS_BETTER[indicator]
        by_alg = {a: g.set_index("seed")["value"] for a, g in block.groupby("algorithm")}
        med = {a: _median(v.to_numpy(dtype=float)) for a, v in by_alg.items()}
        best = min(sorted(by_alg), key=lambda a: _badness(med[a], higher))
        others = [a for a in by_alg if a != best]
        raw_p = []
        for a in others:
            x, y = _finite(by_alg[a]), _finite(by_alg[best])
            if len(x) and len(y) and not (np.ptp(np.r_[x, y]) == 0):
                raw_p.append(float(stats.mannwhitneyu(x, y, alternative="two-sided").pvalue))
            else:
                raw_p.append(1.0)
        adj = dict(zip(others, holm(raw_p), strict=True)) if others else {}
        ranks = _friedman_ranks(by_alg, higher)
        for a, v in by_alg.items():
            vals = v.to_numpy(dtype=float)
            finite = vals[np.isfinite(vals)]
            q1, q3 = np.percentile(finite, [25, 75]) if len(finite) else (np.nan, np.nan)
            rows.append(
                {
                    "problem": problem,
                    "indicator": indicator,
                    "algorithm": a,
                    "n": len(vals),
                    "median": med[a],
                    "iqr": float(q3 - q1),
                    "mean": float(np.mean(finite)) if len(finite) else np.nan,
                    "std": float(np.std(finite, ddof=1)) if len(finite) > 1 else np.nan,
                    "best": best,
                    "p_holm": np.nan if a == best else adj[a],
                    "a12": np.nan if a == best else a12(_finite(v), _finite(by_alg[best]), higher),
                    "friedman_rank": ranks.get(a, np.nan),
                }
            )
    return pd.DataFrame(rows)


def _median(values: np.ndarray) -> float:
    """Median ignoring NaN; NaN if nothing is left."""
    values = values[~np.isnan(values)]
    return float(np.median(values)) if len(values) else float("nan")


def _badness(value: float, higher: bool) -> float:
    """Sort key of a median: smaller is better; NaN last."""
    if np.isnan(value):
        return float("inf")
    return -value if higher else value


def _finite(v: pd.Series) -> np.ndarray:
    arr = v.to_numpy(dtype=float)
    return arr[~np.isnan(arr)]


def _friedman_ranks(by_alg: dict[str, pd.Series], higher: bool) -> dict[str, float]:
    common = sorted(set.intersection(*(set(v.index) for v in by_alg.values()))) if by_alg else []
    if not common or len(by_alg) < 2:
        return {}
    names = sorted(by_alg)
    mat = np.array([[by_alg[a].loc[s] for a in names] for s in common], dtype=float)
    mat = np.where(np.isnan(mat), -np.inf if higher else np.inf, mat)
    ranks = stats.rankdata(-mat if higher else mat, axis=1)
    return dict(zip(names, ranks.mean(axis=0).tolist(), strict=True))


def current_keys(root: Path) -> list[str] | None:
    """Keys of the cells of the last ``bench run`` on this experiment (from experiment.json),
    or ``None`` if unknown (then every stored run is reported)."""
    path = root / "experiment.json"
    try:
        cells = json.loads(path.read_text()).get("cells")
    except (OSError, ValueError):
        return None
    return list(cells) if isinstance(cells, list) else None


def build_report(root: Path) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, ReferenceSet]]:
    """Indicators of the runs of the experiment's last ``bench run`` configuration (runs of
    earlier configurations stay in the store but would mix budgets or populations)."""
    store = RunStore(root)
    keys = current_keys(root)
    stored = set(store.keys())
    runs = [
        store.load(k)
        for k in (sorted(stored) if keys is None else [k for k in keys if k in stored])
    ]
    if not runs:
        raise ValueError(
            f"no finished runs under {str(root)!r}; run `bench run` first (or check --out/--name)"
        )
    tidy, refs = tidy_table(runs)
    return tidy, summary_table(tidy), refs


def write_report(
    root: Path, tidy: pd.DataFrame, summary: pd.DataFrame, refs: dict[str, ReferenceSet]
) -> Path:
    """Write indicators.csv, summary.csv, reference_<i>.csv and reference.json under root/report."""
    out = root / "report"
    out.mkdir(parents=True, exist_ok=True)
    _atomic_csv(tidy, out / "indicators.csv")
    _atomic_csv(summary, out / "summary.csv")
    meta: dict[str, Any] = {}
    for i, (label, ref) in enumerate(sorted(refs.items())):
        name = f"reference_{i}.csv"
        _atomic_csv(
            pd.DataFrame(ref.points, columns=[f"f{j}" for j in range(ref.points.shape[1])]),
            out / name,
        )
        meta[label] = {
            "kind": ref.kind,
            "points": len(ref.points),
            "file": name,
            "ideal": ref.ideal.tolist(),
            "nadir": ref.nadir.tolist(),
            "hv_reference_point": REF_POINT,
        }
    _atomic_text(out / "reference.json", json.dumps(meta, indent=2))
    return out


def _atomic_csv(frame: pd.DataFrame, path: Path) -> None:
    _atomic_text(path, frame.to_csv(index=False))


def _atomic_text(path: Path, text: str) -> None:
    """Write via a uniquely named temporary file and rename (concurrent reports don't mix)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def render(summary: pd.DataFrame, fmt: str) -> str:
    """The summary in ``table`` (plain text), ``markdown`` or ``latex`` form."""
    view = summary.copy()
    cols = [
        "problem",
        "indicator",
        "algorithm",
        "n",
        "median",
        "iqr",
        "mean",
        "std",
        "p_holm",
        "a12",
        "friedman_rank",
    ]
    view = view[cols]
    if fmt == "markdown":
        return (
            view.to_markdown(index=False, floatfmt=".4g")
            if _has_tabulate()
            else _plain_markdown(view)
        )
    if fmt == "latex":
        return view.to_latex(index=False, float_format="%.4g")
    with pd.option_context(
        "display.width", 200, "display.max_rows", 10_000, "display.max_columns", 20
    ):
        return view.to_string(index=False, float_format=lambda v: f"{v:.4g}")


def _has_tabulate() -> bool:
    try:
        import tabulate  # noqa: F401
    except ImportError:
        return False
    return True


def _plain_markdown(view: pd.DataFrame) -> str:
    head = "| " + " | ".join(view.columns) + " |"
    sep = "|" + "---|" * len(view.columns)
    body = [
        "| " + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row) + " |"
        for row in view.itertuples(index=False)
    ]
    return "\n".join([head, sep, *body])
