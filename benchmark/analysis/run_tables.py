"""Per-run tables read from the runs' hypervolume-gap traces (:mod:`.runtimes`): runtimes to
targets, gaps at fixed budgets and at fixed wall times, the first feasible point, and the
final hypervolume the traces computed. :class:`benchmark.results.Results` composes them
with its runs, traces, failed runs and reference sets.

A run that raised has no trace: on a problem with a reference set it reaches nothing (its
runtimes are ``inf``) and its gap is the whole reference hypervolume (an empty archive).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..store import RunConfig, StoredRun
from .report import ReferenceSet, algorithm_label, problem_label
from .runtimes import (
    GapTrace,
    ReferenceScale,
    TraceJob,
    gap_trace,
    prepared_traces,
    runtimes_table,
)
from .targets import TARGETS

__all__ = [
    "at_time_rows",
    "first_feasible_rows",
    "first_generation_of",
    "fixed_budget_gaps",
    "fronts_table",
    "hv_of_traces",
    "problem_groups",
    "records_table",
    "runtime_rows",
    "traces",
]


def traces(
    runs: Sequence[StoredRun], refs: Mapping[str, ReferenceSet], budgets: Sequence[int]
) -> dict[str, GapTrace]:
    """The hypervolume-gap trace of every run against its problem's reference set, by key."""
    scales = {k: ReferenceScale.of(r) for k, r in refs.items()}
    stored = [r for r in runs if r.folder is not None]
    if len(stored) < len(runs):  # runs held in memory: traced here
        return {run.key: gap_trace(run, scales[problem_label(run)]) for run in runs}
    # many runs: traced in worker processes, each answering the targets and the default
    # budgets there, so only events and hypervolumes come back
    jobs = [
        TraceJob(r.key, r.record, str(r.folder), scales[problem_label(r)], TARGETS, tuple(budgets))
        for r in stored
    ]
    return dict(zip((r.key for r in stored), prepared_traces(jobs), strict=True))


def _ident(run: StoredRun) -> dict[str, Any]:
    return {
        "problem": problem_label(run),
        "algorithm": algorithm_label(run),
        "seed": run.config.seed_index,
        "key": run.key,
        "budget": int(run.config.budget),
    }


def _failed_here(failed: Sequence[RunConfig], refs: Mapping[str, ReferenceSet]) -> list[RunConfig]:
    """The runs that raised, on problems with a reference set (a problem none of whose runs
    finished has no reference, so no gap)."""
    return [cfg for cfg in failed if cfg.problem.label in refs]


def first_generation_of(resolved: Any, effective: Any) -> float:
    """The evaluations of a run's first generation: the population its optimiser used (its
    record's ``effective_pop_size``), else its configured ``pop_size``, else 1 (an optimiser
    without generations: every evaluation is its own)."""
    for value in (effective, (resolved or {}).get("pop_size")):
        if isinstance(value, int | float) and not isinstance(value, bool) and value >= 1:
            return float(value)
    return 1.0


def runtime_rows(
    runs: Sequence[StoredRun],
    traces: Mapping[str, GapTrace],
    failed: Sequence[RunConfig],
    refs: Mapping[str, ReferenceSet],
    targets: np.ndarray,
) -> pd.DataFrame:
    """One row per (run, target) (the columns of ``Results.runtimes``)."""
    table = runtimes_table([(_ident(r), traces[r.key]) for r in runs], targets)
    rows = [
        {
            "problem": cfg.problem.label,
            "algorithm": cfg.algorithm.label,
            "seed": cfg.seed_index,
            "key": "",
            "budget": int(cfg.budget),
            "target": t,
            "evaluations": np.inf,
            "seconds": np.inf,
            "length": int(cfg.budget),
            "resolution": "failed",
            "first_generation": first_generation_of(cfg.algorithm.resolved, None),
        }
        for cfg in _failed_here(failed, refs)
        for t in targets
    ]
    first = {
        r.key: first_generation_of(
            r.config.algorithm.resolved, (r.record.get("details") or {}).get("effective_pop_size")
        )
        for r in runs
    }
    table["first_generation"] = table["key"].map(first).astype(float)
    if rows:
        table = pd.concat([table, pd.DataFrame(rows)], ignore_index=True)
    return table


def fixed_budget_gaps(
    runs: Sequence[StoredRun],
    traces: Mapping[str, GapTrace],
    failed: Sequence[RunConfig],
    refs: Mapping[str, ReferenceSet],
    budgets: Sequence[int],
) -> pd.DataFrame:
    """One row per (run, budget): problem, algorithm, seed, budget, gap, resolution."""
    rows = []
    for run in runs:
        trace, ident = traces[run.key], _ident(run)
        gaps = trace.gap(np.asarray(budgets, dtype=float))
        rows += [
            (ident["problem"], ident["algorithm"], ident["seed"], b, g, trace.resolution)
            for b, g in zip(budgets, gaps, strict=True)
        ]
    for cfg in _failed_here(failed, refs):
        hv = ReferenceScale.of(refs[cfg.problem.label]).hv
        rows += [
            (cfg.problem.label, cfg.algorithm.label, cfg.seed_index, b, hv, "failed")
            for b in budgets
        ]
    return pd.DataFrame(
        rows, columns=["problem", "algorithm", "seed", "budget", "gap", "resolution"]
    )


def at_time_rows(
    runs: Sequence[StoredRun],
    traces: Mapping[str, GapTrace],
    failed: Sequence[RunConfig],
    refs: Mapping[str, ReferenceSet],
    seconds: Sequence[float] | Mapping[str, float],
) -> pd.DataFrame:
    """Every run read at fixed wall times (the rows of ``Results.at_time``)."""
    if isinstance(seconds, Mapping):
        chosen = {str(p): [float(t)] for p, t in seconds.items()}
    else:
        times = [float(t) for t in seconds]
        chosen = {r.config.problem.label: times for r in runs}
    if not chosen or any(not t or min(t) < 0 for t in chosen.values()):
        raise ValueError(f"seconds={seconds!r}; give non-negative wall times in seconds")
    rows = []
    for run in runs:
        ident = _ident(run)
        if ident["problem"] not in chosen:
            continue
        times = chosen[ident["problem"]]
        trace = traces[run.key]
        done = trace.evaluations_by(np.asarray(times))
        if np.isnan(done).any():
            raise ValueError(
                f"run {run.key} ({ident['algorithm']} on {ident['problem']}) recorded no "
                "batch times (stored before format 3); re-run it for wall-time tables"
            )
        gaps = trace.gap(done)
        rows += [
            (ident["problem"], ident["algorithm"], ident["seed"], t, g,
             trace.reference_hv - g, e, trace.resolution)
            for t, g, e in zip(times, gaps, done, strict=True)
        ]  # fmt: skip
    for cfg in _failed_here(failed, refs):
        hv = ReferenceScale.of(refs[cfg.problem.label]).hv
        rows += [
            (cfg.problem.label, cfg.algorithm.label, cfg.seed_index, t, hv, 0.0, 0.0, "failed")
            for t in chosen.get(cfg.problem.label, [])
        ]
    columns = ["problem", "algorithm", "seed", "seconds", "gap", "hv", "evaluations"]
    return pd.DataFrame(rows, columns=[*columns, "resolution"])


def first_feasible_rows(
    runs: Sequence[StoredRun],
    traces: Mapping[str, GapTrace],
    failed: Sequence[RunConfig],
    refs: Mapping[str, ReferenceSet],
) -> pd.DataFrame:
    """One row per run: problem, algorithm, seed, first_feasible, seconds, resolution."""
    rows = []
    for run in runs:
        trace, ident = traces[run.key], _ident(run)
        first = trace.first_feasible
        seconds = float(trace.seconds(np.asarray([first]))[0])
        rows.append(
            (ident["problem"], ident["algorithm"], ident["seed"], first, seconds, trace.resolution)
        )
    for cfg in _failed_here(failed, refs):
        rows.append(
            (cfg.problem.label, cfg.algorithm.label, cfg.seed_index, np.inf, np.inf, "failed")
        )
    return pd.DataFrame(
        rows, columns=["problem", "algorithm", "seed", "first_feasible", "seconds", "resolution"]
    )


def hv_of_traces(
    runs: Sequence[StoredRun], traces: Mapping[str, GapTrace], failed: Sequence[RunConfig]
) -> pd.DataFrame | None:
    """The tidy ``hv`` rows from the traces, which computed each run's final hypervolume
    where they were made (in worker processes for many runs) by the report's own arithmetic;
    ``None`` when some trace did not."""
    if any(traces[r.key].final_hv is None for r in runs):
        return None
    rows = [
        (problem_label(r), algorithm_label(r), r.config.seed_index, "hv", traces[r.key].final_hv)
        for r in runs
    ]
    rows += [(c.problem.label, c.algorithm.label, c.seed_index, "hv", np.nan) for c in failed]
    return pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])


def problem_groups(directory: Path, labels: Sequence[str]) -> pd.DataFrame:
    """One row per problem label: ``problem``, ``suite`` (from the experiment's
    ``experiment.json``; ``""`` when listed itself or unknown) and one column per tag of the
    suites' members (``""`` where a problem has no such tag)."""
    import problems as problem_registry

    experiment = directory / "experiment.json"
    listed: Any = None
    if experiment.is_file():
        try:
            listed = json.loads(experiment.read_text()).get("instances")
        except (OSError, ValueError, AttributeError):
            listed = None
    rows: dict[str, dict[str, str]] = {}
    for item in listed if isinstance(listed, list) else []:
        if isinstance(item, dict) and str(item.get("label", "")) in labels:
            rows[str(item["label"])] = {
                "suite": str(item.get("suite") or ""),
                "member": str(item.get("member") or ""),
            }
    tags: dict[tuple[str, str], dict[str, str]] = {}
    from .. import plugins

    for suite in sorted({r["suite"] for r in rows.values() if r["suite"]}):
        try:
            plugins.resolve("suites", suite)  # a suite file is registered on first use
            members = problem_registry.suite_members(suite)
        except ValueError:  # a plug-in suite not installed here, a moved file: no tags
            continue
        for m in members:
            tags[(suite, m.label)] = dict(m.tags)
    names = sorted({k for t in tags.values() for k in t})
    table = []
    for label in labels:
        row = rows.get(label, {"suite": "", "member": ""})
        own = tags.get((row["suite"], row["member"]), {})
        table.append(
            {"problem": label, "suite": row["suite"], **{n: own.get(n, "") for n in names}}
        )
    return pd.DataFrame(table, columns=["problem", "suite", *names])


def fronts_table(runs: Sequence[StoredRun]) -> pd.DataFrame:
    """Every stored front point of ``runs``: problem, algorithm, seed, key, then the
    objective (``f0..``), constraint (``g0..``) and decision-variable (``x0..``) columns."""
    parts = []
    for run in runs:
        frame = run.front.copy()
        frame = frame[sorted(frame.columns, key=lambda c: ("fgx".index(c[0]), int(c[1:])))]
        frame.insert(0, "key", run.key)
        frame.insert(0, "seed", run.config.seed_index)
        frame.insert(0, "algorithm", algorithm_label(run))
        frame.insert(0, "problem", problem_label(run))
        parts.append(frame)
    return pd.concat(parts, ignore_index=True)


def records_table(runs: Sequence[StoredRun]) -> pd.DataFrame:
    """One row per run: key, problem, algorithm, seed, budget, then the flattened
    configuration (``config.*``), counts, timings, details and versions (``environment.*``)."""
    rows = []
    for run in runs:
        rec = run.record
        rows.append(
            {
                "key": run.key,
                "problem": problem_label(run),
                "algorithm": algorithm_label(run),
                "seed": run.config.seed_index,
                "budget": run.config.budget,
                **{k: rec.get(k) for k in ("config", "counts", "timings", "details")},
                "environment": rec.get("environment"),
                "started": rec.get("started"),
                "finished": rec.get("finished"),
            }
        )
    return pd.json_normalize(rows, max_level=3)
