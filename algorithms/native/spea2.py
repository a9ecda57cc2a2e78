"""SPEA2 on arrays: pymoo's ``SPEA2`` (binary tournament by constraint violation, then by SPEA2
fitness; SBX η = 15, p = 0.9; PM η = 20; the archive is the population; survival by strength,
density and, when too many members are non-dominated, nearest-neighbour truncation in
objectives normalised by a hyperplane, whose extreme points are always kept) with the same
random draws, so a run equals pymoo's for the same seed.

pymoo's truncation sorts the distance matrix of the remaining members again for every member it
removes; here each row is sorted once and the lexicographically smallest row is tracked with a
heap as members leave, which selects the same member each time (same values, same ties).
"""

from __future__ import annotations

import heapq
from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga3 import HyperplaneNormalization
from pymoo.algorithms.moo.spea2 import _truncation_candidate
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.termination.default import DefaultMultiObjectiveTermination
from pymoo.util.misc import vectorized_cdist

from .ga import ArrayGA, ArraySurvival, tournament_pairs
from .pop import Pop
from .smsemoa import coin_flips


def pairwise_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """pymoo's ``vectorized_cdist(a, b)`` (Euclidean), (n, k) for a (n, m) and b (k, m), to the
    bit: the squares are summed in column order, which is what numpy's row sum does for fewer
    than eight columns (from eight on it sums pairwise, so pymoo's own function is used)."""
    if a.shape[1] >= 8 or a.shape[1] == 0:
        return np.asarray(vectorized_cdist(a, b))
    d = a[:, None, 0] - b[None, :, 0]
    total = d * d
    for j in range(1, a.shape[1]):
        d = a[:, None, j] - b[None, :, j]
        total += d * d
    return np.sqrt(total, out=total)


def domination(f: np.ndarray) -> np.ndarray:
    """(n, n) bool: row i dominates row j (pymoo's ``calc_domination_matrix(f) == 1``)."""
    smaller = f[:, None, 0] < f[None, :, 0]
    larger = f[:, None, 0] > f[None, :, 0]
    for j in range(1, f.shape[1]):
        smaller |= f[:, None, j] < f[None, :, j]
        larger |= f[:, None, j] > f[None, :, j]
    return smaller & ~larger


def truncate(dists: np.ndarray, n_keep: int) -> np.ndarray:
    """pymoo's SPEA2 truncation of the members whose distances (m, m) (diagonal ∞) are given:
    while more than ``n_keep`` are left, remove the one whose sorted distances to those left
    are lexicographically smallest (the first of equal ones). Returns the kept positions
    (n_keep,), ascending."""
    m = len(dists)
    if m <= n_keep:
        return np.arange(m)
    if np.isnan(dists).any():  # NaN breaks the value order: do exactly what pymoo does
        kept = list(range(m))
        while len(kept) > n_keep:
            i = _truncation_candidate(dists, kept)
            kept = kept[:i] + kept[i + 1 :]
        return np.asarray(kept, dtype=np.intp)
    order = np.argsort(dists, axis=1)
    values = np.take_along_axis(dists, order, axis=1)
    alive = [True] * m
    ptr = [0] * m  # position in ``order[p]`` of p's nearest member still alive
    nearest = order[:, 0].tolist()
    version = [0] * m
    watchers: list[set[int]] = [set() for _ in range(m)]  # p ∈ watchers[q]: q is p's nearest
    for p, q in enumerate(nearest):
        watchers[q].add(p)
    heap = [(v, p, 0) for p, v in enumerate(values[:, 0].tolist())]
    heapq.heapify(heap)

    def next_alive(p: int, t: int) -> int:
        while t < m and not alive[order.item(p, t)]:
            t += 1
        return t

    for _ in range(m - n_keep):
        while True:  # drop entries of removed members and superseded ones
            v, p, ver = heap[0]
            if alive[p] and version[p] == ver:
                break
            heapq.heappop(heap)
        tied = []
        while heap and heap[0][0] == v:
            entry = heapq.heappop(heap)
            if alive[entry[1]] and version[entry[1]] == entry[2]:
                tied.append(entry)
        group = [e[1] for e in tied]  # ascending: the heap orders equal values by position
        pos = {p: ptr[p] for p in group}
        while len(group) > 1:  # compare the next distances of the rows still equal
            nxt = {p: next_alive(p, pos[p] + 1) for p in group}
            if nxt[group[0]] >= m:
                break  # equal to the end: the first one
            pos = nxt
            vals = [values.item(p, pos[p]) for p in group]
            least = min(vals)
            group = [p for p, x in zip(group, vals, strict=True) if x == least]
        j = group[0]
        for entry in tied:
            if entry[1] != j:
                heapq.heappush(heap, entry)
        alive[j] = False
        watchers[nearest[j]].discard(j)
        for p in watchers[j]:
            if not alive[p]:
                continue
            t = next_alive(p, ptr[p] + 1)
            ptr[p] = t
            q = order.item(p, t)
            nearest[p] = q
            version[p] += 1
            watchers[q].add(p)
            heapq.heappush(heap, (values.item(p, t), p, version[p]))
        watchers[j] = set()
    return np.flatnonzero(alive)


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
        raw = strength @ dom  # Σ over dominators j of i of strength[j]
        k = min(int(np.sqrt(n)), n - 1)
        if self.normalize:
            if self.norm is None:
                self.norm = HyperplaneNormalization(f.shape[1])
            self.norm.update(f)
            ideal, nadir = self.norm.ideal_point, self.norm.nadir_point
            scaled = (f - ideal) / (nadir - ideal)
        else:
            scaled = f
        dists = pairwise_distances(scaled, scaled)
        np.fill_diagonal(dists, np.inf)
        if np.isnan(dists).any():
            kth = np.sort(dists, axis=1)[:, k]
        else:
            kth = np.partition(dists, k, axis=1)[:, k]
        density = 1 / (kth + 2)
        fitness = raw + density
        nondominated = np.flatnonzero(~dom.any(axis=0))
        spea_f = fitness.copy()
        if self.normalize:
            assert self.norm is not None and self.norm.extreme_points is not None
            near = pairwise_distances(self.norm.extreme_points, f[nondominated]).argmin(axis=1)
            spea_f[nondominated[near]] = -1.0
        if len(nondominated) < n_survive:
            rest = np.flatnonzero(dom.any(axis=0))
            rest = rest[fitness[rest].argsort()]
            rows = np.concatenate([nondominated, rest[: n_survive - len(nondominated)]])
        elif len(nondominated) > n_survive:
            sub = dists[np.ix_(nondominated, nondominated)]
            rows = nondominated[truncate(sub, n_survive)]
        else:
            rows = nondominated
        data = {**pop.data, "SPEA_F": spea_f, "SPEA_R": raw, "SPEA_D": density}
        return Pop(pop.X, pop.F, pop.G, pop.CV, data).take(rows)


def spea_binary_tournament(pop: Pop, pairs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """pymoo's ``spea_binary_tournament`` on arrays: the winner's row of each pair (k, 2) →
    (k,). A pair with an infeasible member goes to the smaller violation, a feasible pair to
    the smaller ``SPEA_F``; ties are drawn as pymoo draws them (``rng.choice([a, b])`` in pair
    order)."""
    a, b = pairs[:, 0], pairs[:, 1]
    cv_a, cv_b = pop.CV[a], pop.CV[b]
    infeasible = (cv_a > 0.0) | (cv_b > 0.0)
    fitness = pop.data.get("SPEA_F")  # absent while no member was feasible
    if fitness is None:
        fitness = np.full(len(pop), np.nan)
    val_a = np.where(infeasible, cv_a, fitness[a])
    val_b = np.where(infeasible, cv_b, fitness[b])
    take_a, take_b = val_a < val_b, val_b < val_a
    winner = np.where(take_b, b, a)
    tie = np.flatnonzero(~take_a & ~take_b)
    if len(tie):
        winner[tie] = np.where(coin_flips(rng, len(tie)) == 0, a[tie], b[tie])
    return winner


class SPEA2(ArrayGA):
    """pymoo's ``SPEA2(pop_size, n_offsprings=None)`` with its default operators and survival
    (``SPEA2Survival(normalize=True)``), on arrays."""

    def __init__(self, pop_size: int = 100, *, n_offsprings: int | None = None, **kwargs: Any):
        super().__init__(
            pop_size,
            SPEA2Survival(normalize=True),
            crossover=SBX(),
            mutation=PM(),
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
