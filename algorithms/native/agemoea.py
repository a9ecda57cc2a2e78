"""AGE-MOEA on arrays: pymoo's ``AGEMOEA`` as :func:`algorithms._peers.agemoea_class` builds
it (binary tournament by violation, rank and survival score; SBX η = 15, p = 0.9; PM η = 20;
survival by fronts, the first one scored by its estimated geometry), with the same random
draws, so a run equals pymoo's for the same seed.

pymoo's numba kernels (``find_corner_solutions``, ``point_2_line_distance``,
``minkowski_distances``, compiled with ``fastmath``) are called as they are, on the same
inputs, so their results are the same bits; what is rewritten is the Python around them.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from pymoo.core.problem import Problem
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from .ga import ArrayGA, ArraySurvival, coins, tournament_pairs
from .pop import Pop

_UNRANKED = np.iinfo(int).max


def _kernels() -> Any:
    # numba's import is slow: only when an AGE-MOEA runs
    from pymoo.algorithms.moo import age

    return age


class AGEMOEASurvival(ArraySurvival):
    """pymoo's ``AGEMOEASurvival``: whole fronts while they fit, the last one cut by
    survival score. Writes ``rank`` and ``crowding`` into the members' ``data``; the
    survivors keep their order in ``pop``."""

    def __init__(self) -> None:
        self.nds = NonDominatedSorting()

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        f = pop.F.astype(float, copy=False)
        fronts = self.nds.do(f, n_stop_if_ranked=n_survive)
        front_no = np.full(len(f), _UNRANKED, dtype=int)
        for i, front in enumerate(fronts):
            front_no[front] = i
        last_no = len(fronts) - 1
        selected = front_no < last_no
        crowd = np.zeros(len(f))

        first = f[fronts[0]]
        ideal = np.min(first, axis=0)
        crowd[fronts[0]], p, normalization = survival_score(first, ideal)
        # pymoo scores the fronts between the first and the last, not the last one
        for front in fronts[1:last_no]:
            with np.errstate(divide="ignore", invalid="ignore"):
                scaled = f[front] / normalization
            dist = _kernels().AGEMOEASurvival.minkowski_distances(scaled, ideal[None, :], p=p)
            crowd[front] = 1.0 / dist.squeeze()

        last = fronts[last_no]
        order = np.argsort(crowd[last])[::-1]
        selected[last[order[: n_survive - np.sum(selected)]]] = True
        out = pop.with_data(rank=front_no, crowding=crowd)
        return out.take(np.flatnonzero(selected))


def survival_score(front: np.ndarray, ideal: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """pymoo's ``AGEMOEASurvival.survival_score`` for a first front (m, n_obj) and the ideal
    point (n_obj,): (scores (m,), the geometry's p, the normalisation (n_obj,)).

    pymoo picks the members greedily, each time the one whose two nearest picked members
    are farthest, rebuilding the remaining × picked distance matrix and partitioning it at
    every pick: O(m) NumPy calls of O(m²) work. Here each member keeps its two smallest
    distances from the picked ones (row ``j`` of the distances, scaled by ``j``'s norm, as
    pymoo indexes them), updated by the newest pick: the same minima (no arithmetic
    but min and max), the same sum, the same first maximum. The pairwise distances are
    pymoo's per-row expression for the pairs above the diagonal (the same element-wise
    operations and the same short sums over the objectives), mirrored."""
    age = _kernels()
    given = front
    front = np.round(front, 12)
    m, n = front.shape
    crowd = np.zeros(m)
    if m < n:
        return crowd, 1, np.max(front, axis=0)
    front = front - ideal
    extreme = age.find_corner_solutions(front)
    front, normalization = age.normalize(front, extreme)
    crowd[extreme] = np.inf
    picked = np.zeros(m, dtype=bool)
    picked[extreme] = True
    p = age.AGEMOEASurvival.compute_geometry(front, extreme, n)
    nn = np.linalg.norm(front, p, axis=1)
    nn[nn < 1e-8] = 1
    distances = _pairwise_distances(front, p)
    distances[distances < 1e-8] = 1e-8
    distances = distances / nn[:, None]
    if not np.isfinite(distances).all():  # NaN and inf order differently under min/max
        return age.AGEMOEASurvival().survival_score(given.copy(), ideal)
    # a picked member's minima are -inf: it stays out of every later argmax without a mask
    first = np.full(m, np.inf)
    second = np.full(m, np.inf)
    larger = np.empty(m)
    for j in np.flatnonzero(picked):
        _add_pick(distances[j], first, second, larger)
    first[picked] = second[picked] = -np.inf
    n_picked = int(picked.sum())
    score = np.empty(m)
    for _ in range(m - n_picked):
        if n_picked > 1:
            np.add(first, second, out=score)
        else:
            score[:] = first
        best = int(score.argmax())
        crowd[best] = score[best]
        n_picked += 1
        _add_pick(distances[best], first, second, larger)
        first[best] = second[best] = -np.inf
    return crowd, p, normalization


@lru_cache(maxsize=8)
def _upper_triangle(m: int) -> tuple[np.ndarray, np.ndarray]:
    return np.triu_indices(m, 1)


def _pairwise_distances(front: np.ndarray, p: float) -> np.ndarray:
    """pymoo's ``pairwise_distances`` (m, n) → (m, m): row i is
    ``np.sum(np.abs(front[i] - front) ** p, 1) ** (1 / p)``. ``|a − b|`` is ``|b − a|`` to
    the bit, so only the upper triangle is raised to the powers (half of pymoo's ``pow``
    calls, the cost here) and mirrored; the diagonal is ``0 ** p`` summed, 0 for p > 0."""
    m = len(front)
    rows, cols = _upper_triangle(m)
    upper = np.sum(np.abs(front[rows] - front[cols]) ** p, axis=1) ** (1 / p)
    out = np.zeros((m, m))
    out[rows, cols] = upper
    out[cols, rows] = upper
    return out


def _add_pick(
    column: np.ndarray, first: np.ndarray, second: np.ndarray, larger: np.ndarray
) -> None:
    """Fold the distances ``column`` (m,) from a new pick into each member's two smallest
    (``first`` ≤ ``second``, (m,), in place; ``larger`` is scratch)."""
    np.maximum(first, column, out=larger)
    np.minimum(second, larger, out=second)
    np.minimum(first, column, out=first)


def rank_and_crowding_tournament(
    pop: Pop, pairs: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """pymoo's ``binary_tournament`` with ``comp_by_rank_and_crowding`` on arrays: the
    winner's row of each pair (k, 2) → (k,). A pair with an infeasible member goes to the
    smaller violation; a feasible one to the smaller rank, then the larger crowding. Ties
    are drawn with ``rng.choice([a, b])`` one per tie in pair order (made here as one
    ``rng.integers(0, 2, k)``, which consumes and returns exactly what k such calls do)."""
    a, b = pairs[:, 0], pairs[:, 1]
    cv_a, cv_b = pop.CV[a], pop.CV[b]
    infeasible = (cv_a > 0.0) | (cv_b > 0.0)
    rank = pop.data.get("rank")
    crowd = pop.data.get("crowding")
    if rank is None or crowd is None:  # no member was ever feasible
        rank = crowd = np.full(len(pop), np.nan)
    r_a, r_b, c_a, c_b = rank[a], rank[b], crowd[a], crowd[b]
    feasible = ~infeasible
    by_cv = infeasible & (cv_a != cv_b)
    by_rank = feasible & (r_a != r_b)
    by_crowd = feasible & (r_a == r_b) & (c_a != c_b)
    a_wins = (by_cv & (cv_a < cv_b)) | (by_rank & (r_a < r_b)) | (by_crowd & (c_a > c_b))
    winner = np.where(a_wins, a, b)
    tie = np.flatnonzero(~(by_cv | by_rank | by_crowd))
    if len(tie):
        pick = coins(rng, len(tie))
        winner[tie] = np.where(pick == 0, a[tie], b[tie])
    return winner


class AGEMOEA(ArrayGA):
    """pymoo's ``AGEMOEA(pop_size)`` with its default operators, on arrays."""

    def __init__(self, pop_size: int = 100, **kwargs: Any) -> None:
        super().__init__(pop_size, AGEMOEASurvival(), advance_after_initial_infill=True, **kwargs)

    def _select(
        self, pop: Pop, n_select: int, n_parents: int, rng: np.random.Generator
    ) -> np.ndarray:
        pairs = tournament_pairs(n_select, n_parents, len(pop), rng)
        return rank_and_crowding_tournament(pop, pairs, rng).reshape(n_select, n_parents)

    def _optimum_rows(self) -> np.ndarray:
        """pymoo's AGE-MOEA reports the rank-0 members, in population order (feasible,
        non-dominated ones only, through our ``FeasibleFront``)."""
        pop = self.arrays
        assert pop is not None
        if not pop.feasible.any():
            return np.empty(0, dtype=np.intp)
        from moocore import is_nondominated

        rows = np.flatnonzero((pop.data["rank"] == 0) & pop.feasible)
        return rows[is_nondominated(pop.F[rows])]
