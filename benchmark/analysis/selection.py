"""Which stored runs and solutions the figures show: the best-median run of each algorithm,
the algorithms ranked by median hypervolume, the EAF duels worth drawing, and a solution
picked from a front (the knee, or the minimum of one objective).

Pure functions of the stored runs and the tidy indicator table (columns problem, algorithm,
seed, indicator, value): :class:`benchmark.results.Results` and the figure table
(:mod:`benchmark.figures.table`) call them, so that ``bench plot``, the HTML page and a
notebook pick the same runs.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..figures.table import PICKS
from ..indicators import normalize
from ..store import StoredRun
from .report import algorithm_label, problem_label

#: with more algorithms than this, the EAF differences drawn are those of the best one (by
#: median hypervolume) against its ``EAFDIFF_RIVALS`` runners-up instead of every pair
EAFDIFF_ALL_PAIRS = 4
EAFDIFF_RIVALS = 3


def best_median_runs(runs: list[StoredRun], tidy: pd.DataFrame, label: str) -> dict[str, StoredRun]:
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
    point nearest the ideal after normalising by ``ideal`` and ``nadir``, each (m,)) or the
    minimum of f1, f2 or f3."""
    f = run.objectives()
    x = run.decisions()
    if pick == "knee":
        idx = int(np.argmin(np.linalg.norm(normalize(f, ideal, nadir), axis=1)))
    elif pick in ("min-f1", "min-f2", "min-f3"):
        idx = int(np.argmin(f[:, int(pick[-1]) - 1]))
    else:
        raise ValueError(f"pick={pick!r}; use one of {', '.join(PICKS)}")
    return x[idx]
