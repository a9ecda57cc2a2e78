"""Which stored runs and solutions the figures show: the best-median run of each algorithm,
the algorithms ranked by median hypervolume, the EAF duels worth drawing, and a solution
picked from a front (the knee, or the minimum of one objective).

Functions of an experiment's :class:`~benchmark.results.Results` (its runs and tidy
indicator table) that the figures (:mod:`benchmark.figures.views`) and the figure table call,
so that ``bench plot``, the HTML page and a notebook pick the same runs.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..indicators import normalize
from ..store import StoredRun
from .picks import PICKS, check_pick
from .report import algorithm_label, problem_label

if TYPE_CHECKING:
    from ..results import Results

__all__ = [
    "PICKS",
    "best_median_runs",
    "check_pick",
    "choose_problem",
    "eaf_duels",
    "eaf_runs",
    "median_runs",
    "members",
    "pick_solution",
    "ranked",
    "ranked_algorithms",
    "solution",
]

#: with more algorithms than this, the EAF differences drawn are those of the best one (by
#: median hypervolume) against its ``EAFDIFF_RIVALS`` runners-up instead of every pair
EAFDIFF_ALL_PAIRS = 4
EAFDIFF_RIVALS = 3


def choose_problem(results: Results, problem: str | None) -> str:
    """The label of ``problem`` in ``results`` (``None``: the only one), or ``ValueError``
    listing the labels."""
    labels = results.problems()
    if problem is None:
        if len(labels) == 1:
            return labels[0]
        raise ValueError(f"choose a problem: one of {', '.join(labels)}")
    if problem not in labels:
        raise ValueError(f"problem {problem!r} is not in these results; one of {', '.join(labels)}")
    return problem


def members(results: Results, label: str) -> list[StoredRun]:
    """The finished runs of problem ``label``, in key order."""
    return [r for r in results.runs if problem_label(r) == label]


def ranked_algorithms(results: Results, problem: str | None = None) -> list[str]:
    """The problem's algorithms by median hypervolume, best first."""
    label = choose_problem(results, problem)
    summary = results.summary()
    hv = summary[(summary.problem == label) & (summary.indicator == "hv")]
    return [str(a) for a in hv.sort_values("median", ascending=False).algorithm]


def best_median_runs(results: Results, problem: str | None = None) -> dict[str, StoredRun]:
    """Per algorithm, the run whose hv is the median (lower median for even counts)."""
    label = choose_problem(results, problem)
    return median_runs(members(results, label), results.tidy(), label)


def eaf_runs(results: Results, problem: str | None = None) -> dict[str, list[np.ndarray]]:
    """Per algorithm, each run's feasible objectives (n_i, m) in raw units, in seed order;
    a run without a feasible point, or one that raised, is an empty (0, m) array: it
    attains nothing but counts as a run in every attainment level (the EAF's runs)."""
    label = choose_problem(results, problem)
    m = int(results.reference_sets()[label].points.shape[1])
    keyed: dict[str, list[tuple[int, np.ndarray]]] = {}
    for r in members(results, label):
        f = r.objectives() if len(r.front) else np.empty((0, m))
        keyed.setdefault(algorithm_label(r), []).append((r.config.seed_index, f))
    for cfg in results.failed:
        if cfg.problem.label == label:
            keyed.setdefault(cfg.algorithm.label, []).append((cfg.seed_index, np.empty((0, m))))
    return {
        alg: [f for _, f in sorted(runs, key=lambda t: t[0])] for alg, runs in sorted(keyed.items())
    }


def solution(
    results: Results,
    problem: str | None = None,
    algorithm: str | None = None,
    *,
    seed: int | None = None,
    pick: str = "knee",
) -> tuple[StoredRun, np.ndarray]:
    """(run, decision vector) of the ``pick`` (knee, min-f1, min-f2, min-f3, or the row
    number of a front member, ``"0"`` first) in the front of ``algorithm``'s run with ``seed``
    (default: its best-median run). A run without a
    feasible point raises :class:`~benchmark.figures.table.NotDrawn` (a ``ValueError``): the
    figures built on it become a note, not a crash."""
    from ..figures.table import NotDrawn

    label = choose_problem(results, problem)
    check_pick(pick)
    runs = members(results, label)
    candidates = [r for r in runs if algorithm in (None, algorithm_label(r))]
    algs = sorted({algorithm_label(r) for r in candidates})
    if len(algs) != 1:
        valid = sorted({algorithm_label(r) for r in runs})
        raise ValueError(f"choose an algorithm: one of {', '.join(valid)}")
    if seed is None:
        run = best_median_runs(results, label)[algs[0]]
    else:
        found = [r for r in candidates if r.config.seed_index == seed]
        if not found:
            raise ValueError(f"no run of {algs[0]} with seed {seed} for {label}")
        run = found[0]
    if not len(run.front):
        raise NotDrawn(
            f"run {run.key} ({algs[0]}, seed {run.config.seed_index}) has no feasible point"
        )
    ref = results.reference_sets()[label]
    return run, pick_solution(run, pick, ref.ideal, ref.nadir)


def median_runs(runs: list[StoredRun], tidy: pd.DataFrame, label: str) -> dict[str, StoredRun]:
    """Per algorithm of problem ``label``, the run whose hv is the median over its seeds
    (the lower median for even counts; ties broken by seed)."""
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


def ranked(algorithms: Sequence[str], by_rank: Sequence[str]) -> list[str]:
    """``algorithms`` best first: in the order of ``by_rank`` (e.g. by median hypervolume),
    then those ``by_rank`` does not hold, by name."""
    known = [a for a in by_rank if a in set(algorithms)]
    return known + sorted(set(algorithms) - set(known))


def eaf_duels(
    algorithms: Sequence[str],
    by_rank: Sequence[str],
    all_pairs: int | None = None,
    rivals: int | None = None,
) -> list[tuple[str, str]]:
    """The pairs (a, b) of ``algorithms`` whose EAF difference is drawn, the duel of the two
    best (by ``by_rank``) first, then by the better one's rank and the other's.

    Up to ``all_pairs`` (default :data:`EAFDIFF_ALL_PAIRS`) algorithms: every pair, each in
    name order (a < b); beyond, the best against its ``rivals`` (default
    :data:`EAFDIFF_RIVALS`) runners-up (a is the best): the duels that matter, without the
    quadratic number of figures."""
    all_pairs = EAFDIFF_ALL_PAIRS if all_pairs is None else all_pairs
    rivals = EAFDIFF_RIVALS if rivals is None else rivals
    order = ranked(algorithms, by_rank)
    if len(order) <= all_pairs:
        pairs = list(itertools.combinations(sorted(order), 2))
    else:
        pairs = [(order[0], other) for other in order[1 : rivals + 1]]
    position = {a: k for k, a in enumerate(order)}
    return sorted(pairs, key=lambda p: sorted((position[p[0]], position[p[1]])))


def pick_solution(run: StoredRun, pick: str, ideal: np.ndarray, nadir: np.ndarray) -> np.ndarray:
    """Decision vector (n_var,) of the ``pick`` in the run's feasible front: the knee (the
    point nearest the ideal after normalising by ``ideal`` and ``nadir``, each (m,)), the
    minimum of f1, f2 or f3, or row ``int(pick)`` of the stored front."""
    check_pick(pick)
    f = run.objectives()
    x = run.decisions()
    if pick == "knee":
        idx = int(np.argmin(np.linalg.norm(normalize(f, ideal, nadir), axis=1)))
    elif pick in ("min-f1", "min-f2", "min-f3"):
        idx = int(np.argmin(f[:, int(pick[-1]) - 1]))
    else:
        idx = int(pick)
        if idx >= len(x):
            raise ValueError(
                f"pick={pick!r}: the front of run {run.key} has {len(x)} members (0..{len(x) - 1})"
            )
    return x[idx]
