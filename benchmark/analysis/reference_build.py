"""Making reference collections (``bench reference build`` and ``bench reference analytic``,
docs/references.md): the entries and the ``made`` record of a collection file
(:mod:`.references` reads and checks them).

* :func:`union_entries`: per problem identity of stored runs, the non-dominated union of their
  feasible fronts, and :func:`campaign_record`, what made them (algorithms, budgets, seeds,
  run keys), read from the runs' own records;
* :func:`analytic_entries`: the sampled analytic front of every built-in suite member whose
  registry entry has one, as the report computes it (``problem.pareto_front()``), keyed by the
  problem identity an experiment records for that member.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..store import ComponentConfig, StoredRun
from . import references
from .report import analytic_front


def union_entries(
    runs: Sequence[StoredRun], earlier: Sequence[references.FixedReference] = ()
) -> tuple[list[dict[str, Any]], list[str]]:
    """One ``"union"`` entry per problem identity of ``runs`` and of the ``earlier`` sets (the
    sets of collections joined to this one), in the order of the problem labels, from their
    feasible fronts and those sets' points, and the labels of the problems left out because
    nothing has a feasible point (``ValueError`` when that leaves nothing)."""
    groups: dict[str, tuple[str, Any, list[np.ndarray]]] = {}
    for run in runs:
        cfg = run.config.problem
        group = groups.setdefault(references.identity_key(cfg), (cfg.label, cfg.identity(), []))
        if len(run.front):
            group[2].append(run.objectives())
    for ref in earlier:
        groups.setdefault(ref.identity_key, (ref.problem, ref.identity, []))[2].append(ref.points)
    entries, left_out = [], []
    for label, identity, parts in sorted(groups.values(), key=lambda g: g[0]):
        if not parts:
            left_out.append(label)
            continue
        points = references.nondominated_union(parts)
        entries.append(references.make_entry(label, identity, "union", points))
    if not entries:
        raise ValueError("no run has a feasible point: there is no reference set to make")
    return entries, left_out


def campaign_record(
    runs: Sequence[StoredRun],
    sources: Sequence[str],
    n_failed: int = 0,
    without: Sequence[str] = (),
) -> dict[str, Any]:
    """How a union collection was made, from the runs' records: the experiments ``sources``
    (by name: a file that travels records no machine path), the algorithms (label →
    identity) and the labels left out on purpose (``without``), budgets, master seeds and seed
    indices, the commits of trajbench the runs were made with, the number of runs (and of runs
    that raised, left out) and every run key. ``budgets`` are the evaluation budgets of the
    runs that had no time budget, ``time_budgets`` the seconds of those that had one."""
    algorithms: dict[str, Any] = {}
    per_algorithm: collections.Counter[str] = collections.Counter()
    for run in runs:
        alg = run.config.algorithm
        algorithms.setdefault(alg.label, alg.identity())
        per_algorithm[alg.label] += 1
    return {
        "how": "non-dominated union of the feasible fronts of a reference campaign's runs, per "
        "problem identity",
        "experiments": list(sources),
        "algorithms": dict(sorted(algorithms.items())),
        "without_algorithms": sorted(without),
        "runs_per_algorithm": dict(sorted(per_algorithm.items())),
        # a time-budgeted run's evaluation budget is only its cap: its seconds say what it had
        "budgets": sorted({r.config.budget for r in runs if r.config.time_budget is None}),
        "time_budgets": sorted(
            {r.config.time_budget for r in runs if r.config.time_budget is not None}
        ),
        "master_seeds": sorted({r.config.seed_master for r in runs}),
        "seed_indices": sorted({r.config.seed_index for r in runs}),
        "commits": sorted(
            {str(c) for r in runs if (c := (r.record.get("environment") or {}).get("git_commit"))}
        ),
        "problems": len({references.identity_key(r.config.problem) for r in runs}),
        "runs": len(runs),
        "failed_runs_left_out": int(n_failed),
        "keys": sorted(r.key for r in runs),
    }


def analytic_members() -> list[tuple[str, ComponentConfig]]:
    """(suite, problem configuration) of every member of a built-in suite whose registry
    entry has an analytic front, configured exactly as an experiment of that suite records
    it (so the identity keys match the runs')."""
    import problems
    from algorithms.core.registry import BUILTIN

    from .. import plugins
    from ..experiments.cells import plan
    from ..experiments.config import Experiment

    suites = [
        s
        for s in problems.suite_names()
        if problems.describe_suite(s).origin == BUILTIN
        and any(plugins.resolve("problems", m.problem).analytic_front for m in _members(s))
    ]
    out: list[tuple[str, ComponentConfig]] = []
    for suite in suites:
        exp = Experiment(suites=[suite], algorithms=["random"], seeds=1, budget=100, pop=10)
        for cell in plan(exp):
            cfg = cell.config.problem
            if (cfg.facts or {}).get("analytic_front"):
                out.append((suite, cfg))
    return out


def _members(suite: str) -> tuple[Any, ...]:
    import problems

    return problems.suite_members(suite)


def analytic_entries(
    progress: Callable[[str], None] | None = None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The ``"analytic"`` entries of every member of :func:`analytic_members` and the
    ``made`` record (which suites, which members, how the fronts were computed)."""
    entries = []
    made_suites: dict[str, list[str]] = {}
    for suite, cfg in analytic_members():
        front = analytic_front(cfg)
        if front is None:  # declared but not computed: nothing to fix
            continue
        entries.append(references.make_entry(cfg.label, cfg.identity(), "analytic", front))
        made_suites.setdefault(suite, []).append(cfg.label)
        if progress is not None:
            progress(f"{suite}/{cfg.label}: {len(front)} points")
    made = {
        "how": "problem.pareto_front() of every built-in suite member whose registry entry has "
        "an analytic front (computed locally, default sampling), with the problem identity an "
        "experiment of the suite records",
        "command": "bench reference analytic --out benchmark/references/analytic-v1.json.gz",
        "suites": made_suites,
    }
    return entries, made
