"""NSGA-III on arrays: pymoo's ``NSGA3`` as :class:`algorithms._peers.NSGA3` builds it (the
largest Das–Dennis lattice of at most ``pop_size`` directions for the problem's number of
objectives; tournament by constraint violation, else at random; SBX η = 30, p = 1; PM η = 20;
reference-direction survival with hyperplane normalisation), with the same random draws, so a
run equals pymoo's for the same seed.

The survival keeps pymoo's state across generations: the ideal, worst and extreme points of
its :class:`~pymoo.algorithms.moo.nsga3.HyperplaneNormalization` (pymoo's own object, fed the
same fronts), and the members it reports as ``opt``.

One draw cannot be reproduced, because pymoo itself does not make it reproducibly: when both
members of a tournament are infeasible with exactly equal violations, pymoo's
``comp_by_cv_then_random`` calls ``compare`` without a generator, and pymoo's
``default_random_state`` then draws from a fresh, OS-seeded ``np.random.default_rng()``. The
seeded generator is untouched either way, so the two runs only part when such a tie is
between two distinct members (a member paired with itself wins either way); we draw from a
fresh generator there too (:meth:`NSGA3._unseeded_choice`), as pymoo does. It is not rare:
OSY's violations tie between distinct members in 4 of 12 seeds at pop 60 within 2,030
evaluations, and pymoo's own runs of such a seed then differ from one another.
``NSGA3(seeded_ties=True)`` draws those ties from the run's generator instead, in pair order
with the others (what pymoo does once its ``compare`` is handed ``random_state``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga3 import HyperplaneNormalization, associate_to_niches
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from .._adapters import das_dennis
from .ga import ArrayGA, ArraySurvival, coins, tournament_pairs
from .pop import Pop


class ReferenceDirectionSurvival(ArraySurvival):
    """pymoo's ``ReferenceDirectionSurvival`` for directions ``ref_dirs`` (k, n_obj): whole
    fronts while they fit, the last one filled by niching around the directions. Writes
    ``rank``, ``niche`` and ``dist_to_niche`` into the members it keeps; ``opt`` is the
    :class:`Pop` pymoo reports (members of the first front closest to a direction)."""

    def __init__(self, ref_dirs: np.ndarray) -> None:
        self.ref_dirs = ref_dirs
        self.norm = HyperplaneNormalization(ref_dirs.shape[1])
        self.nds = NonDominatedSorting()
        self.opt: Pop | None = None

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        f = pop.F.astype(float, copy=False)
        fronts, rank = self.nds.do(f, return_rank=True, n_stop_if_ranked=n_survive)
        self.norm.update(f, nds=fronts[0])
        ideal, nadir = self.norm.ideal_point, self.norm.nadir_point

        # from here on only the members up to the splitting front, front after front
        order = np.concatenate(fronts)
        sizes = np.array([len(front) for front in fronts])
        ends = np.cumsum(sizes)
        f, rank = f[order], rank[order]
        niche, dist, dist_matrix = associate_to_niches(f, self.ref_dirs, ideal, nadir)
        pop = pop.take(order)
        pop.data.update(rank=rank, niche=niche, dist_to_niche=dist)

        # pymoo's intersect(fronts[0], closest): the first front is rows 0 … ends[0]-1
        closest = np.unique(dist_matrix[:, np.unique(niche)].argmin(axis=0))
        best = closest[closest < ends[0]]
        self.opt = pop.take(best if len(best) else np.arange(ends[0]))

        if len(pop) <= n_survive:
            return pop
        n_ref = len(self.ref_dirs)
        start = int(ends[-1] - sizes[-1])
        if len(fronts) == 1:
            n_remaining = n_survive
            niche_count = np.zeros(n_ref, dtype=int)
        else:
            niche_count = np.bincount(niche[:start], minlength=n_ref)
            n_remaining = n_survive - start
        last = np.arange(start, len(pop))
        chosen = niching(n_remaining, niche_count, niche[last], dist[last], rng)
        return pop.take(np.concatenate([np.arange(start), last[chosen]]))


def niching(
    n_remaining: int,
    niche_count: np.ndarray,
    niche_of: np.ndarray,
    dist_to_niche: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray:
    """pymoo's NSGA-III ``niching``: ``n_remaining`` positions in the last front (whose
    members' niches and distances are ``niche_of``, ``dist_to_niche``, (n,)), drawn with the
    same ``permutation`` and ``shuffle`` calls in the same order. ``niche_count`` (n_ref,)
    is updated in place.

    pymoo looks a niche's open members up with ``np.where`` over the whole front at every
    pick; here each niche keeps its open members in a list, in the same ascending order, so
    the shuffle (same length, same draws on a list as on an array) gives the same pick."""
    n_ref = len(niche_count)
    sizes = np.bincount(niche_of, minlength=n_ref)
    ordered = np.argsort(niche_of, kind="stable").tolist()
    bounds = np.concatenate([[0], np.cumsum(sizes)]).tolist()
    members = [ordered[bounds[k] : bounds[k + 1]] for k in range(n_ref)]
    # Python's min keeps the first of equal keys, as np.argmin does, but not around NaN
    dist: Any = dist_to_niche if np.isnan(dist_to_niche).any() else dist_to_niche.tolist()
    open_left = sizes.copy()
    survivors: list[int] = []
    while len(survivors) < n_remaining:
        n_select = n_remaining - len(survivors)
        open_niches = np.flatnonzero(open_left)
        counts = niche_count[open_niches]
        next_niches = open_niches[counts == counts.min()]
        next_niches = next_niches[rng.permutation(len(next_niches))[:n_select]]
        for k in next_niches.tolist():
            group = members[k]
            if len(group) == 1:  # a shuffle of one draws nothing
                pick = group[0]
            else:
                candidates = group.copy()
                rng.shuffle(candidates)
                if niche_count[k] != 0:
                    pick = candidates[0]
                elif isinstance(dist, list):
                    pick = min(candidates, key=dist.__getitem__)
                else:
                    pick = candidates[int(np.argmin(dist[candidates]))]
            group.remove(pick)
            open_left[k] -= 1
            survivors.append(pick)
            niche_count[k] += 1
    return np.array(survivors, dtype=np.intp)


def cv_then_random(
    pop: Pop, pairs: np.ndarray, rng: np.random.Generator, unseeded: Any | None
) -> np.ndarray:
    """pymoo's ``comp_by_cv_then_random`` on arrays: the winner's row of each pair (k, 2) →
    (k,). A pair with an infeasible member goes to the smaller violation; a feasible pair is
    drawn with ``rng.choice([a, b])``. Equal violations are drawn by ``unseeded([a, b])``
    (pymoo's generator-less ``compare``; skipped when a is b, where either draw gives a) or,
    with ``unseeded=None``, by ``rng`` like a feasible pair. The ``rng`` draws, one per pair
    in pair order, are made as one :func:`~.ga.coins` call, which consumes and returns
    exactly what k ``rng.choice([a, b])`` calls do."""
    a, b = pairs[:, 0], pairs[:, 1]
    cv_a, cv_b = pop.CV[a], pop.CV[b]
    infeasible = (cv_a > 0.0) | (cv_b > 0.0)
    winner = np.where(cv_b < cv_a, b, a)
    cv_tie = infeasible & (cv_a == cv_b)
    drawn = np.flatnonzero(~infeasible if unseeded is not None else ~infeasible | cv_tie)
    if len(drawn):
        pick = coins(rng, len(drawn))
        winner[drawn] = np.where(pick == 0, a[drawn], b[drawn])
    if unseeded is not None:
        for i in np.flatnonzero(cv_tie & (a != b)):
            winner[i] = unseeded([a[i], b[i]])
    return winner


class NSGA3(ArrayGA):
    """pymoo's ``NSGA3`` as :class:`algorithms._peers.NSGA3` (``pop_size`` members, the
    largest Das–Dennis lattice of at most ``pop_size`` directions), on arrays.

    ``seeded_ties=True`` draws a tournament between equally infeasible members from the
    run's generator (as pymoo would if its ``compare`` were given one), which makes every
    run reproducible; the default mirrors pymoo, whose draw there is not."""

    def __init__(self, pop_size: int = 100, *, seeded_ties: bool = False, **kwargs: Any) -> None:
        self.seeded_ties = seeded_ties
        self._ref_dir_budget = pop_size
        self.ref_dirs = das_dennis(3, pop_size)
        kwargs.setdefault("crossover", SBX(eta=30, prob=1.0))
        super().__init__(
            pop_size,
            ReferenceDirectionSurvival(self.ref_dirs),
            advance_after_initial_infill=True,
            **kwargs,
        )

    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        # as LazyReferenceDirections: a new lattice (and survival) only for another dimension
        if self.ref_dirs.shape[1] != problem.n_obj:
            self.ref_dirs = das_dennis(problem.n_obj, self._ref_dir_budget)
            self.survival = ReferenceDirectionSurvival(self.ref_dirs)
        super()._setup(problem, **kwargs)

    @staticmethod
    def _unseeded_choice(pair: list[Any]) -> Any:
        return np.random.default_rng().choice(pair)

    def _select(
        self, pop: Pop, n_select: int, n_parents: int, rng: np.random.Generator
    ) -> np.ndarray:
        pairs = tournament_pairs(n_select, n_parents, len(pop), rng)
        unseeded = None if self.seeded_ties else self._unseeded_choice
        winners = cv_then_random(pop, pairs, rng, unseeded)
        return winners.reshape(n_select, n_parents)

    # pymoo's NSGA3._set_optimum: the survival's pick while a member is feasible
    def _reported(self, source: Pop) -> Pop:
        return self.arrays_opt()

    def arrays_opt(self) -> Pop:
        """What pymoo reports as ``opt``, filtered as ``FeasibleFront`` does: the feasible
        non-dominated members of the survival's pick (first of duplicates kept); empty while
        no member is feasible."""
        pop = self.arrays
        assert pop is not None
        survival = self.survival
        assert isinstance(survival, ReferenceDirectionSurvival)
        opt = survival.opt
        if not pop.feasible.any() or opt is None:
            return pop.take(np.empty(0, dtype=np.intp))
        from moocore import is_nondominated

        rows = np.flatnonzero(opt.feasible)
        return opt.take(rows[is_nondominated(opt.F[rows])])
