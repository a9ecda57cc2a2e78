"""NSGA-II on arrays: pymoo's ``NSGA2`` (binary tournament by constraint violation, Pareto
dominance and crowding; SBX η = 15, p = 0.9; PM η = 20; rank-and-crowding survival) with the
same random draws, so a run equals pymoo's for the same seed."""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.problem import Problem
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from pymoo.util.randomized_argsort import randomized_argsort

from .ga import ArrayGA, ArraySurvival, coins, tournament_pairs
from .pop import Pop


class RankAndCrowding(ArraySurvival):
    """pymoo's ``RankAndCrowding`` survival (crowding ``cd``): whole fronts while they fit, the
    last one cut by crowding distance (ties broken by ``randomized_argsort``). Writes
    ``rank`` and ``crowding`` into the survivors' ``data``."""

    def __init__(self) -> None:
        self.nds = NonDominatedSorting()
        self.crowding = get_crowding_function("cd")

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        f = pop.F.astype(float, copy=False)
        rank = _column(pop, "rank")
        crowding = _column(pop, "crowding")
        survivors: list[np.ndarray] = []
        n_kept = 0
        for k, front in enumerate(self.nds.do(f, n_stop_if_ranked=n_survive)):
            keep = np.arange(len(front))
            if n_kept + len(front) > n_survive:
                n_remove = n_kept + len(front) - n_survive
                dist = self.crowding.do(f[front, :], n_remove=n_remove)
                keep = randomized_argsort(
                    dist, order="descending", method="numpy", random_state=rng
                )
                keep = keep[:-n_remove]
            else:
                dist = self.crowding.do(f[front, :], n_remove=0)
            rank[front] = k
            crowding[front] = dist
            survivors.append(front[keep])
            n_kept += len(keep)
        out = pop.with_data(rank=rank, crowding=crowding)
        return out.take(np.concatenate(survivors) if survivors else np.empty(0, dtype=np.intp))


def _column(pop: Pop, name: str) -> np.ndarray:
    """A float copy of ``pop.data[name]`` (NaN where never set)."""
    values = pop.data.get(name)
    return np.full(len(pop), np.nan) if values is None else values.astype(float, copy=True)


def binary_tournament(pop: Pop, pairs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """pymoo's NSGA-II ``binary_tournament`` (``comp_by_dom_and_crowding``) on arrays: the
    winner's row of each pair (k, 2) → (k,). An infeasible pair is decided by the smaller
    violation, a feasible one by Pareto dominance, then by the larger crowding distance; ties
    are drawn as pymoo's ``rng.choice([a, b])`` in pair order (:func:`~.ga.coins`)."""
    a, b = pairs[:, 0], pairs[:, 1]
    cv_a, cv_b = pop.CV[a], pop.CV[b]
    fa, fb = pop.F[a], pop.F[b]
    winner = np.full(len(pairs), -1, dtype=np.intp)
    tie = np.zeros(len(pairs), dtype=bool)
    infeasible = (cv_a > 0.0) | (cv_b > 0.0)
    winner[infeasible & (cv_a < cv_b)] = a[infeasible & (cv_a < cv_b)]
    winner[infeasible & (cv_b < cv_a)] = b[infeasible & (cv_b < cv_a)]
    tie |= infeasible & (cv_a == cv_b)
    # Dominator.get_relation: a dominates when never worse and once better
    a_better = np.any(fa < fb, axis=1)
    b_better = np.any(fb < fa, axis=1)
    feasible = ~infeasible
    a_dom = feasible & a_better & ~b_better
    b_dom = feasible & b_better & ~a_better
    winner[a_dom] = a[a_dom]
    winner[b_dom] = b[b_dom]
    crowd = _column(pop, "crowding")  # absent while no member was feasible
    open_ = feasible & ~a_dom & ~b_dom
    cd_a, cd_b = crowd[a], crowd[b]
    by_a = open_ & (cd_a > cd_b)
    by_b = open_ & (cd_a < cd_b)
    winner[by_a] = a[by_a]
    winner[by_b] = b[by_b]
    tie |= open_ & ~by_a & ~by_b
    ties = np.flatnonzero(tie)
    winner[ties] = np.where(coins(rng, len(ties)) == 0, a[ties], b[ties])
    return winner


class NSGA2(ArrayGA):
    """pymoo's ``NSGA2(pop_size)`` with its default operators, on arrays."""

    def __init__(self, pop_size: int = 100, **kwargs: Any) -> None:
        super().__init__(pop_size, RankAndCrowding(), advance_after_initial_infill=True, **kwargs)

    def _select(
        self, pop: Pop, n_select: int, n_parents: int, rng: np.random.Generator
    ) -> np.ndarray:
        pairs = tournament_pairs(n_select, n_parents, len(pop), rng)
        return binary_tournament(pop, pairs, rng).reshape(n_select, n_parents)

    def _optimum_rows(self) -> np.ndarray:
        """pymoo's NSGA-II reports the rank-0 members (feasible ones only, through our
        ``FeasibleFront``)."""
        pop = self.arrays
        assert pop is not None
        if not pop.feasible.any():
            return np.empty(0, dtype=np.intp)
        rows = np.flatnonzero((pop.data["rank"] == 0) & pop.feasible)
        return rows[_nondominated(pop.F[rows])]


def _nondominated(f: np.ndarray) -> np.ndarray:
    from moocore import is_nondominated

    return np.asarray(is_nondominated(f), dtype=bool)
