"""SPEA2 on arrays: pymoo's ``SPEA2`` (binary tournament by constraint violation, then by SPEA2
fitness; SBX η = 15, p = 0.9; PM η = 20; the archive is the population; survival by strength
and density, topped up by fitness or cut by nearest-neighbour truncation, in objectives
normalised by pymoo's ``HyperplaneNormalization``, whose extreme points' nearest members get
the best fitness) with the same random draws, so a run equals pymoo's for the same seed.

The survival is also CMOPSO's (:mod:`.cmopso`, without normalisation), as in pymoo.

pymoo's truncation sorts the distance matrix of the remaining members again for every member it
removes; here each row is sorted once and the lexicographically smallest row is tracked with a
heap as members leave, which selects the same member each time (same values, same ties). The
smallest nearest distance is always held by two members, each other's nearest, so a removal
compares rows beyond their first key: mostly such a pair, compared without the general loop.

The normalisation's state (ideal, worst and extreme points so far) lives in the survival, one
per algorithm. pymoo's ``SPEA2`` takes its survival from a default argument, one object shared
by every instance: only the deep copy ``minimize`` makes keeps its runs apart.
"""

from __future__ import annotations

import functools
import heapq
import math
from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga3 import HyperplaneNormalization
from pymoo.algorithms.moo.spea2 import _truncation_candidate
from pymoo.core.crossover import Crossover
from pymoo.core.mutation import Mutation
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.termination.default import DefaultMultiObjectiveTermination
from scipy.spatial.distance import cdist

from .ga import ArrayGA, ArraySurvival, coins, tournament_pairs
from .pop import Pop


def squared_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The squared Euclidean distances (n, k) of a (n, m) and b (k, m) that pymoo's
    ``vectorized_cdist(a, b)`` takes the root of, to the bit: for fewer than eight columns
    numpy's row sum adds the squares in column order (from eight on it sums pairwise, and
    pymoo's own expression is used). scipy's ``sqeuclidean`` adds them in the same order and is
    used when a check on awkward values finds it equal (it would not be if built to fuse the
    multiply-adds)."""
    m = a.shape[1]
    if m >= 8 or m == 0:
        u, v = np.repeat(a, len(b), axis=0), np.tile(b, (len(a), 1))
        return np.reshape(((u - v) ** 2).sum(axis=1), (len(a), len(b)))
    a, b = a.astype(float, copy=False), b.astype(float, copy=False)
    if _scipy_sums_in_column_order():
        return np.asarray(cdist(a, b, "sqeuclidean"))
    return _column_order_squares(a, b)


def _column_order_squares(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a[:, None, 0] - b[None, :, 0]
    total = d * d
    for j in range(1, a.shape[1]):
        d = a[:, None, j] - b[None, :, j]
        total += d * d
    return total


@functools.cache
def _scipy_sums_in_column_order() -> bool:
    rng = np.random.default_rng(0)
    for m in range(1, 8):
        a = rng.normal(size=(64, m)) * 10.0 ** rng.integers(-8, 8, size=(64, m))
        b = rng.normal(size=(64, m)) * 10.0 ** rng.integers(-8, 8, size=(64, m))
        if not np.array_equal(cdist(a, b, "sqeuclidean"), _column_order_squares(a, b)):
            return False
    return True


def pairwise_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """pymoo's ``vectorized_cdist(a, b)`` (Euclidean), (n, k), to the bit."""
    return np.sqrt(squared_distances(a, b))


def domination(f: np.ndarray) -> np.ndarray:
    """(n, n) bool: row i dominates row j (pymoo's ``calc_domination_matrix(f) == 1``)."""
    smaller = f[:, None, 0] < f[None, :, 0]
    for j in range(1, f.shape[1]):
        smaller |= f[:, None, j] < f[None, :, j]
    # i is larger somewhere than j exactly where j is smaller somewhere than i
    return smaller & ~smaller.T


_LARGEST_FINITE = np.array(np.finfo(float).max).view(np.int64)


def row_order(squared: np.ndarray) -> np.ndarray:
    """The columns of each row of ``squared`` (m, m) (values ≥ 0, no NaN) in ascending order
    of value, equal values in any order: (m, m), what ``np.argsort(squared, axis=1)`` gives
    up to the order of equal values.

    numpy sorts values several times faster than it sorts indices, so the column is packed
    into the low bits of each value's bit pattern and the packed values are sorted (for
    doubles ≥ 0 the pattern orders as the value; ∞, whose packed pattern would be a NaN that
    the sort may rewrite, is packed as the largest finite value). Packing can only misorder
    values that agree in all other bits: such neighbours are checked on the exact values and
    a row where one is out of order is sorted exactly."""
    m = len(squared)
    bits = max(1, (m - 1).bit_length())
    low = np.int64((1 << bits) - 1)
    # in place where possible: fresh temporaries of this size cost more than the operations
    keys = np.ascontiguousarray(squared, dtype=float).view(np.int64)
    packed = np.minimum(keys, _LARGEST_FINITE)
    np.bitwise_and(packed, ~low, out=packed)
    np.bitwise_or(packed, np.arange(m, dtype=np.int64), out=packed)
    packed.view(np.float64).sort(axis=1)
    cols = (packed & low).astype(np.intp, copy=False)
    high = np.right_shift(packed, bits, out=packed)
    same = high[:, 1:] == high[:, :-1]
    if same.any():
        r, t = np.nonzero(same)
        wrong = squared[r, cols[r, t]] > squared[r, cols[r, t + 1]]
        if wrong.any():
            bad = np.unique(r[wrong])
            cols[bad] = np.argsort(squared[bad], axis=1)
    return cols


def truncate(squared: np.ndarray, n_keep: int) -> np.ndarray:
    """pymoo's SPEA2 truncation of the members whose squared distances (m, m) (diagonal ∞) are
    given: while more than ``n_keep`` are left, remove the one whose sorted distances to those
    left are lexicographically smallest (the first of equal ones). Returns the kept positions
    (n_keep,), ascending.

    The rows are ordered by squared distance (:func:`row_order`), an order of the distances
    too (the root is monotone); the distances themselves, which decide what is equal, are
    taken where needed."""
    m = len(squared)
    if m <= n_keep:
        return np.arange(m)
    if np.isnan(squared).any():  # NaN breaks the value order: do exactly what pymoo does
        dists = np.sqrt(squared)
        kept = list(range(m))
        while len(kept) > n_keep:
            i = _truncation_candidate(dists, kept)
            kept = kept[:i] + kept[i + 1 :]
        return np.asarray(kept, dtype=np.intp)
    order = row_order(squared)
    neighbour, entry, root = order.item, squared.item, math.sqrt
    alive = [True] * m
    ptr = [0] * m  # position in ``order[p]`` of p's nearest member still alive
    nearest = order[:, 0].tolist()
    first = np.sqrt(squared[np.arange(m), nearest]).tolist()  # the first key of p's row
    watchers: list[list[int]] = [[] for _ in range(m)]  # p ∈ watchers[q]: q is p's nearest
    for p, q in enumerate(nearest):
        watchers[q].append(p)
    # one entry per member and value of ``first``: an entry is stale once its member is
    # removed or its first key has grown
    heap = list(zip(first, range(m), strict=True))
    heapq.heapify(heap)
    pop, push = heapq.heappop, heapq.heappush
    for _ in range(m - n_keep):
        while True:
            v, p = pop(heap)
            if alive[p] and first[p] == v:
                break
        tied = [p]
        while heap and heap[0][0] == v:
            p = pop(heap)[1]
            if alive[p] and first[p] == v:
                tied.append(p)
        if len(tied) == 2:  # the usual case, a pair of mutual nearest members: unrolled
            j = _pair_loser(tied[0], tied[1], ptr, alive, neighbour, entry, m)
        else:
            j = _group_loser(tied, ptr, alive, neighbour, entry, m)
        for p in tied:
            if p != j:
                push(heap, (v, p))
        alive[j] = False
        for p in watchers[j]:
            if not alive[p] or nearest[p] != j:
                continue  # an old registration
            t = ptr[p] + 1
            while not alive[neighbour(p, t)]:
                t += 1
            ptr[p] = t
            q = nearest[p] = neighbour(p, t)
            watchers[q].append(p)
            x = root(entry(p, q))
            if x != first[p]:
                first[p] = x
                push(heap, (x, p))
    return np.flatnonzero(alive)


def _pair_loser(
    a: int, b: int, ptr: list[int], alive: list[bool], neighbour: Any, entry: Any, m: int
) -> int:
    """Of two rows equal in their nearest live distance, the one to remove: the first whose
    next live distance is smaller, ``a`` (the earlier) if they are equal to the end."""
    ta, tb, root = ptr[a], ptr[b], math.sqrt
    while True:
        ta += 1
        while ta < m and not alive[neighbour(a, ta)]:
            ta += 1
        if ta >= m:
            return a
        tb += 1
        while not alive[neighbour(b, tb)]:  # b has as many live members as a
            tb += 1
        x, y = root(entry(a, neighbour(a, ta))), root(entry(b, neighbour(b, tb)))
        if x != y:
            return a if x < y else b


def _group_loser(
    tied: list[int], ptr: list[int], alive: list[bool], neighbour: Any, entry: Any, m: int
) -> int:
    """:func:`_pair_loser` for rows ``tied`` (ascending)."""
    root = math.sqrt
    group, pos = tied, [ptr[p] for p in tied]
    while len(group) > 1:  # the rows still equal: compare their next distances
        for i, p in enumerate(group):
            t = pos[i] + 1
            while t < m and not alive[neighbour(p, t)]:
                t += 1
            pos[i] = t
        if pos[0] >= m:
            break  # equal to the end: the first one
        keys = [root(entry(p, neighbour(p, t))) for p, t in zip(group, pos, strict=True)]
        least = min(keys)
        if keys.count(least) < len(keys):
            kept = [i for i, x in enumerate(keys) if x == least]
            group, pos = [group[i] for i in kept], [pos[i] for i in kept]
    return group[0]


class SPEA2Survival(ArraySurvival):
    """pymoo's ``SPEA2Survival(normalize, filter_infeasible)``: fitness = raw strength (sum of
    the strengths of a member's dominators) + density 1 / (σ_k + 2), σ_k the distance to the
    k-th nearest member, k = ⌊√n⌋; the non-dominated members survive, topped up by fitness or
    truncated by distance. With ``normalize`` the objectives are scaled by pymoo's
    ``HyperplaneNormalization`` (kept over the run) and the members nearest its extreme points
    get fitness −1. Writes ``SPEA_F``, ``SPEA_R`` and ``SPEA_D``."""

    def __init__(self, normalize: bool = False, filter_infeasible: bool = True) -> None:
        self.normalize = normalize
        self.filter_infeasible = filter_infeasible
        self.norm: HyperplaneNormalization | None = None

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        f = pop.F.astype(float, copy=False)
        n = len(pop)
        dom = domination(f)
        strength = dom.sum(axis=1)
        # Σ over dominators j of i of strength[j]: integers far below 2⁵³, so a float product
        # (BLAS) is exact and faster than numpy's integer one
        raw = (strength.astype(float) @ dom).astype(strength.dtype)
        k = min(int(np.sqrt(n)), n - 1)
        if self.normalize:
            if self.norm is None:
                self.norm = HyperplaneNormalization(f.shape[1])
            self.norm.update(f)
            ideal, nadir = self.norm.ideal_point, self.norm.nadir_point
            scaled = (f - ideal) / (nadir - ideal)
        else:
            scaled = f
        squared = squared_distances(scaled, scaled)
        np.fill_diagonal(squared, np.inf)
        dominated = dom.any(axis=0)
        nondominated = np.flatnonzero(~dominated)
        if len(nondominated) < n_survive:
            need = np.arange(n)  # the dominated ones are ranked by fitness
        elif len(nondominated) > n_survive:
            sub = squared[nondominated][:, nondominated]
            need = nondominated[truncate(sub, n_survive)]
        else:
            need = nondominated
        # the density only of the members it ranks or that survive (the others are dropped
        # with their attributes); the k-th smallest distance is the root of the k-th smallest
        # square (NaN aside)
        near_sq = squared[need]
        if np.isnan(near_sq).any():
            kth = np.sort(np.sqrt(near_sq), axis=1)[:, k]
        else:
            near_sq.partition(k, axis=1)  # a copy already: in place
            kth = np.sqrt(near_sq[:, k])
        density = np.full(n, np.nan)
        density[need] = 1 / (kth + 2)
        fitness = raw + density
        spea_f = fitness.copy()
        if self.normalize:
            assert self.norm is not None and self.norm.extreme_points is not None
            near = pairwise_distances(self.norm.extreme_points, f[nondominated]).argmin(axis=1)
            spea_f[nondominated[near]] = -1.0
        if len(nondominated) < n_survive:
            rest = np.flatnonzero(dominated)
            rest = rest[fitness[rest].argsort()]
            rows = np.concatenate([nondominated, rest[: n_survive - len(nondominated)]])
        else:
            rows = need
        return pop.with_data(SPEA_F=spea_f, SPEA_R=raw, SPEA_D=density).take(rows)


def violation_first_winners(
    pop: Pop, pairs: np.ndarray, a_wins: np.ndarray, b_wins: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """The winner's row of each pair (k, 2) → (k,) in pymoo's binary tournaments that look at
    the violations first: a pair with an infeasible member goes to the smaller violation, a
    feasible pair as ``a_wins`` / ``b_wins`` (k,) say; ties are drawn as pymoo draws them
    (``rng.choice([a, b])`` in pair order)."""
    a, b = pairs[:, 0], pairs[:, 1]
    cv_a, cv_b = pop.CV[a], pop.CV[b]
    infeasible = (cv_a > 0.0) | (cv_b > 0.0)
    take_a = np.where(infeasible, cv_a < cv_b, a_wins)
    take_b = np.where(infeasible, cv_b < cv_a, b_wins)
    winner = np.where(take_b, b, a)
    tie = np.flatnonzero(~take_a & ~take_b)
    if len(tie):
        winner[tie] = np.where(coins(rng, len(tie)) == 0, a[tie], b[tie])
    return winner


def spea_binary_tournament(pop: Pop, pairs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """pymoo's ``spea_binary_tournament`` on arrays: the winner's row of each pair (k, 2) →
    (k,), a feasible pair going to the smaller ``SPEA_F``."""
    fitness = pop.data.get("SPEA_F")  # absent while no member was feasible
    if fitness is None:
        fitness = np.full(len(pop), np.nan)
    fa, fb = fitness[pairs[:, 0]], fitness[pairs[:, 1]]
    return violation_first_winners(pop, pairs, fa < fb, fb < fa, rng)


class SPEA2(ArrayGA):
    """pymoo's ``SPEA2(pop_size, crossover=SBX(), mutation=PM(), n_offsprings=None)`` with its
    survival ``SPEA2Survival(normalize=True)``, on arrays; other keywords go to
    :class:`ArrayGA` (``sampling``, ``eliminate_duplicates``, pymoo's ``Algorithm`` options)."""

    def __init__(
        self,
        pop_size: int = 100,
        *,
        crossover: Crossover | None = None,
        mutation: Mutation | None = None,
        n_offsprings: int | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            pop_size,
            SPEA2Survival(normalize=True),
            crossover=SBX() if crossover is None else crossover,
            mutation=PM() if mutation is None else mutation,
            n_offsprings=n_offsprings,
            advance_after_initial_infill=True,
            **kwargs,
        )
        # as pymoo's SPEA2 (an explicit termination is given to ``setup``/``minimize``)
        self.termination = DefaultMultiObjectiveTermination()

    def _select(
        self, pop: Pop, n_select: int, n_parents: int, rng: np.random.Generator
    ) -> np.ndarray:
        pairs = tournament_pairs(n_select, n_parents, len(pop), rng)
        return spea_binary_tournament(pop, pairs, rng).reshape(n_select, n_parents)
