"""MOEA/D on arrays: :class:`algorithms.moead.ConstrainedParallelMOEAD` (pymoo's
``ParallelMOEAD`` flow with Deb-feasibility neighbour replacement) with the same random draws,
so a run equals the reference's for the same seed.

A generation, as pymoo's ``ParallelMOEAD``: a random order of the weights (the first
``n_offsprings`` of a permutation); for each, two parents from its neighbourhood (probability
``prob_neighbor_mating``) or from the whole population; SBX (η = 20, p = 1) and PM (η = 20) on
all matings at once; one of the two children of each pool drawn at random; one evaluation
call; the ideal point updated; then the offspring replace neighbours one after the other.

The replacement is where the reference spends its time (a decomposition call and Individual
assignments per offspring). It is sequential, but each weight's slot evolves on its own: an
offspring replaces the slot's current occupant when it is strictly better under Deb's rules,
which order solutions totally by (CV, decomposed value if feasible). A slot therefore ends
with the first minimum of that key over its occupant and its candidates in offspring order,
which a few unbuffered minimum reductions (``np.minimum.at``) find for every slot at once.
Should a key be NaN (no total order) the replacement runs one offspring at a time as the
reference does. PBI is computed on numpy in the order of pymoo's compiled kernel (equal bit
for bit, a third of its cost).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pymoo.algorithms.moo.moead import default_decomp
from pymoo.core.problem import Problem
from pymoo.decomposition.pbi import PBI
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from scipy.spatial.distance import cdist

from .._adapters import das_dennis
from .ga import ArrayGA, ArraySurvival, crossover_arrays, mutation_arrays
from .pop import Pop


class _NoSurvival(ArraySurvival):
    """MOEA/D replaces neighbours instead of selecting survivors."""


class MOEAD(ArrayGA):
    """``ConstrainedParallelMOEAD(pop_size, n_neighbors, prob_neighbor_mating)`` on arrays:
    the largest Das–Dennis lattice of at most ``pop_size`` weights for the problem's number of
    objectives (the population size), ``n_neighbors`` nearest weights per weight (itself
    included), PBI for ≥ 3 objectives and Tchebycheff for 2 (pymoo's defaults)."""

    def __init__(
        self,
        pop_size: int = 100,
        n_neighbors: int = 15,
        prob_neighbor_mating: float = 0.7,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            pop_size,
            _NoSurvival(),
            crossover=SBX(prob=1.0, eta=20),
            mutation=PM(prob_var=None, eta=20),
            eliminate_duplicates=False,
            **kwargs,
        )
        self._ref_dir_budget = pop_size
        self.n_neighbors = n_neighbors
        self.prob_neighbor_mating = float(prob_neighbor_mating)
        self.ref_dirs: np.ndarray = das_dennis(3, pop_size)
        self.neighbors: np.ndarray | None = None
        self.decomposition: Any = None
        self.ideal: np.ndarray | None = None
        self.indices: np.ndarray | None = None

    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        if self.ref_dirs.shape[1] != problem.n_obj:
            self.ref_dirs = das_dennis(problem.n_obj, self._ref_dir_budget)
        self.pop_size = len(self.ref_dirs)
        self.n_offsprings = self.pop_size
        # the reference's neighbourhoods: itself first, then by distance (quicksort ties)
        order = np.argsort(cdist(self.ref_dirs, self.ref_dirs), axis=1, kind="quicksort")
        self.neighbors = order[:, : self.n_neighbors]
        self._neighbor_lists: list[list[int]] = self.neighbors.tolist()
        self.decomposition = default_decomp(problem)

    def _initialize_arrays(self, infills: Pop, rng: np.random.Generator) -> None:
        self.ideal = np.min(infills.F, axis=0)

    # --- mating ------------------------------------------------------------------------
    def _mate(self, n_offsprings: int, rng: np.random.Generator) -> np.ndarray:
        """ParallelMOEAD's ``_infill``: (n_offsprings, n_var) positions, one per weight in
        ``self.indices``."""
        pop = self.arrays
        assert pop is not None and self.neighbors is not None
        indices = rng.permutation(len(pop))[:n_offsprings]
        parents = self._parents(indices, len(pop), rng)
        x = crossover_arrays(self.crossover, self.problem, pop.X[parents.T], rng)
        x = mutation_arrays(self.mutation, self.problem, x, rng)
        # pymoo pools consecutive rows of the flattened (children × matings) array, two by two
        pools = x.reshape(n_offsprings, -1, x.shape[1])
        # one ``choice`` per pool of two is one 32-bit Lemire draw each, as is this vector
        pick = rng.integers(0, pools.shape[1], size=n_offsprings)
        self.indices = indices
        return pools[np.arange(n_offsprings), pick]

    def _parents(self, indices: np.ndarray, n_pop: int, rng: np.random.Generator) -> np.ndarray:
        """pymoo's ``NeighborhoodSelection`` for the weights ``indices``: parents' rows
        (n, 2)."""
        assert self.neighbors is not None
        prob = self.prob_neighbor_mating
        random, permutation = rng.random, rng.permutation
        neighbors = self._neighbor_lists
        n_nbr = self.neighbors.shape[1]
        parents: list[Any] = []
        # plain Python lists: per-element numpy indexing would cost more than the draws
        for k in indices.tolist():
            if random() < prob:
                first, second = _neighbour_pair(rng, n_nbr)
                row = neighbors[k]
                parents.append((row[first], row[second]))
            else:
                parents.append(permutation(n_pop)[:2].tolist())
        return np.array(parents, dtype=np.intp).reshape(len(indices), 2)

    # --- replacement -------------------------------------------------------------------
    def _advance_arrays(self, infills: Pop | None, rng: np.random.Generator) -> None:
        pop = self.arrays
        assert pop is not None and infills is not None and self.indices is not None
        assert self.ideal is not None
        self.ideal = np.min(np.vstack([self.ideal, infills.F]), axis=0)
        winner = self._winners(pop, infills, self.indices)
        if winner is None:
            winner = self._winners_in_turn(pop, infills, self.indices)
        n_pop = len(pop)
        rows = np.where(winner < 0, np.arange(n_pop), n_pop + winner)
        both = Pop.merge(dataclasses.replace(pop, data={}), dataclasses.replace(infills, data={}))
        self.arrays = both.take(rows)

    def _decomposed(self, f: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """The decomposed value of each row of ``f`` (n, m) for the matching row of
        ``weights`` (n, m) at the current ideal point, (n,)."""
        dec = self.decomposition
        if type(dec) is PBI:
            return pbi(f, weights, self.ideal - dec.eps, dec.theta)
        return np.asarray(
            dec.do(f, weights=weights, _type="one_to_one", ideal_point=self.ideal)
        ).reshape(-1)

    def _winners(self, pop: Pop, off: Pop, indices: np.ndarray) -> np.ndarray | None:
        """(n_pop,) the offspring that ends in each slot (−1: the occupant stays), or None
        when a NaN key leaves no total order."""
        assert self.neighbors is not None
        nbrs = self.neighbors[indices]
        n_nbr = nbrs.shape[1]
        slots = nbrs.reshape(-1)
        n_pop = len(pop)
        # the occupants' and the candidates' values in one call (the kernel works row by row)
        fv = self._decomposed(
            np.concatenate([pop.F, np.repeat(off.F, n_nbr, axis=0)]),
            np.concatenate([self.ref_dirs, self.ref_dirs[slots]]),
        )
        cv = np.concatenate([pop.CV, np.repeat(off.CV, n_nbr)])
        feasible = cv <= 0
        by_cv = np.where(feasible, 0.0, cv)
        by_fv = np.where(feasible, fv, 0.0)
        if np.isnan(by_cv).any() or np.isnan(by_fv).any():
            return None
        # entries: the occupants first, then the candidates in offspring order, so the first
        # entry of a slot that reaches its minimum is the one the sequential rule keeps
        slot = np.concatenate([np.arange(n_pop), slots])
        least_cv = np.full(n_pop, np.inf)
        np.minimum.at(least_cv, slot, by_cv)
        tied = by_cv == least_cv[slot]
        least_fv = np.full(n_pop, np.inf)
        np.minimum.at(least_fv, slot[tied], by_fv[tied])
        best = np.flatnonzero(tied & (by_fv == least_fv[slot]))
        first = np.full(n_pop, len(slot))
        np.minimum.at(first, slot[best], best)
        return np.where(first < n_pop, -1, (first - n_pop) // max(n_nbr, 1))

    def _winners_in_turn(self, pop: Pop, off: Pop, indices: np.ndarray) -> np.ndarray:
        """The reference's replacement, one offspring after the other: (n_pop,) as
        :meth:`_winners`."""
        assert self.neighbors is not None
        f, cv = pop.F.copy(), pop.CV.copy()
        winner = np.full(len(pop), -1)
        for i, k in enumerate(indices):
            nbrs = self.neighbors[k]
            weights = self.ref_dirs[nbrs]
            fv = self._decomposed(f[nbrs], weights)
            off_fv = self._decomposed(np.repeat(off.F[i : i + 1], len(nbrs), axis=0), weights)
            off_cv = off.CV[i]
            better = np.where((cv[nbrs] <= 0) & (off_cv <= 0), off_fv < fv, off_cv < cv[nbrs])
            hit = nbrs[better]
            f[hit], cv[hit], winner[hit] = off.F[i], off_cv, i
        return winner


def _neighbour_pair(rng: np.random.Generator, n: int) -> tuple[int, int]:
    """``rng.choice(n, 2, replace=False)`` (n ≥ 2) with the same draws, for half its cost.

    numpy samples the pair by Floyd's method, a bounded draw in [0, n − 2] and one in
    [0, n − 1] that becomes n − 1 when it repeats the first, and then shuffles it with a
    bounded draw in [0, 1]; ``integers`` makes the same bounded draws (32-bit Lemire).
    """
    integers = rng.integers
    first = int(integers(0, n - 1))
    second = int(integers(0, n))
    if second == first:
        second = n - 1
    return (second, first) if integers(0, 2) == 0 else (first, second)


def pbi(f: np.ndarray, weights: np.ndarray, utopian: np.ndarray, theta: float) -> np.ndarray:
    """pymoo's PBI value of each row of ``f`` (n, m) for the matching row of ``weights``
    (n, m), (n,): d1 + θ·d2 with d1 the projection on the weight and d2 the distance to it.

    The same operations in the same order as pymoo's compiled ``calc_distance_to_weights``
    (sums over the objectives from the first, ``d1 · w / ‖w‖`` left to right), so the values
    are equal bit for bit, at a third of its cost.
    """
    norm = np.linalg.norm(weights, axis=1)
    fs = f - utopian
    acc = fs[:, 0] * weights[:, 0]
    for j in range(1, f.shape[1]):
        acc = acc + fs[:, j] * weights[:, j]
    d1 = acc / norm
    sq = np.zeros(len(f))
    for j in range(f.shape[1]):
        t = fs[:, j] - d1 * weights[:, j] / norm
        sq = sq + t * t
    return d1 + theta * np.sqrt(sq)
