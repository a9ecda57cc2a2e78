"""SMS-EMOA on arrays: pymoo's ``SMSEMOA`` (binary tournament by constraint violation and Pareto
dominance; SBX η = 15, p = 0.9; PM η = 20; ``pop_size`` offspring per generation; survival by
least hypervolume contribution, normalised by the parents' ideal and nadir points) with the same
random draws, so a run equals pymoo's for the same seed.

The hypervolume contributions are moocore's (the kernel pymoo calls), recomputed after every
removal on the same points in the same order as pymoo does; only the Python wrapper around the
kernel is bypassed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from moocore import hv_contributions
from pymoo.core.crossover import Crossover
from pymoo.core.mutation import Mutation
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from pymoo.util.normalization import normalize

from .ga import ArrayGA, ArraySurvival, tournament_pairs
from .pop import Pop
from .spea2 import violation_first_winners

try:  # moocore's compiled kernel behind ``hv_contributions``
    from moocore._moocore import ffi as _ffi
    from moocore._moocore import lib as _lib
except ImportError:  # pragma: no cover - another moocore layout: use the public function
    _ffi = _lib = None


def least_contributor_removal(f: np.ndarray, ref: np.ndarray, n_remove: int) -> np.ndarray:
    """Rows of ``f`` (n, m) kept after removing, ``n_remove`` times, the point of least
    hypervolume contribution w.r.t. ``ref`` (m,) among those left (first of equal least
    contributions), as pymoo's survival does with ``np.delete``; (n − n_remove,) ascending."""
    keep = np.arange(len(f))
    if n_remove <= 0:
        return keep
    # rows are shifted up in place of np.delete's copies: the kernel sees the same points in
    # the same order, so it returns the same contributions
    points = np.array(f, dtype=float, order="C", copy=True)
    n, m = points.shape
    if _lib is None:
        for _ in range(n_remove):
            i = int(np.argmin(hv_contributions(points[:n], ref=ref)))
            points[i : n - 1] = points[i + 1 : n]
            keep[i : n - 1] = keep[i + 1 : n]
            n -= 1
        return keep[:n]
    hvc = np.empty(len(points))
    hvc_p = _ffi.from_buffer("double []", hvc)
    points_p = _ffi.from_buffer("double []", points)
    ref = np.ascontiguousarray(ref, dtype=float)
    ref_p = _ffi.from_buffer("double []", ref)
    kernel = _lib.hv_contributions
    for _ in range(n_remove):
        kernel(hvc_p, points_p, n, m, ref_p, True)
        i = int(hvc[:n].argmin())
        points[i : n - 1] = points[i + 1 : n]
        keep[i : n - 1] = keep[i + 1 : n]
        n -= 1
    return keep[:n]


class LeastHypervolumeContributionSurvival(ArraySurvival):
    """pymoo's ``LeastHypervolumeContributionSurvival``: whole fronts while they fit; the front
    that does not is normalised by ``ideal``/``nadir`` and loses its least contributor (reference
    point 1 + ``eps`` in every objective) until it fits. ``ideal``/``nadir`` are the
    algorithm's ``survival_bounds`` when it sets them, else those of the rows given. Writes ``rank``."""

    def __init__(self, eps: float = 10.0) -> None:
        self.eps = eps
        self.nds = NonDominatedSorting()

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        f = pop.F.astype(float, copy=False)
        bounds = getattr(algorithm, "survival_bounds", None)
        ideal, nadir = (f.min(axis=0), f.max(axis=0)) if bounds is None else bounds
        rank = np.full(len(pop), np.nan)
        survivors: list[np.ndarray] = []
        n_kept = 0
        for k, front in enumerate(self.nds.do(f, n_stop_if_ranked=n_survive)):
            rank[front] = k
            n_remove = n_kept + len(front) - n_survive
            if n_remove > 0:
                ref = np.full(problem.n_obj, 1.0 + self.eps)
                front = front[
                    least_contributor_removal(normalize(f[front], ideal, nadir), ref, n_remove)
                ]
            survivors.append(front)
            n_kept += len(front)
        rows = np.concatenate(survivors) if survivors else np.empty(0, dtype=np.intp)
        return pop.with_data(rank=rank).take(rows)


def cv_and_dom_tournament(pop: Pop, pairs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """pymoo's SMS-EMOA ``cv_and_dom_tournament`` on arrays: the winner's row of each pair
    (k, 2) → (k,), a feasible pair going to the dominating member."""
    fa, fb = pop.F[pairs[:, 0]], pop.F[pairs[:, 1]]
    # Dominator.get_relation: a dominates when never worse and once better
    a_better = np.any(fa < fb, axis=1)
    b_better = np.any(fb < fa, axis=1)
    return violation_first_winners(pop, pairs, a_better & ~b_better, b_better & ~a_better, rng)


class SMSEMOA(ArrayGA):
    """pymoo's ``SMSEMOA(pop_size, crossover=SBX(), mutation=PM(), n_offsprings=None,
    normalize=True)`` on arrays; ``eps`` is the survival's reference-point offset (pymoo's
    ``LeastHypervolumeContributionSurvival(eps)``); other keywords go to :class:`ArrayGA`
    (``sampling``, ``eliminate_duplicates``, pymoo's ``Algorithm`` options)."""

    def __init__(
        self,
        pop_size: int = 100,
        *,
        crossover: Crossover | None = None,
        mutation: Mutation | None = None,
        n_offsprings: int | None = None,
        normalize: bool = True,
        eps: float = 10.0,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            pop_size,
            LeastHypervolumeContributionSurvival(eps),
            crossover=SBX() if crossover is None else crossover,
            mutation=PM() if mutation is None else mutation,
            n_offsprings=n_offsprings,
            advance_after_initial_infill=True,
            **kwargs,
        )
        self.normalize = normalize
        #: (ideal, nadir) for the survival, None → from the rows it is given
        self.survival_bounds: tuple[np.ndarray, np.ndarray] | None = None

    def _advance_arrays(self, infills: Pop | None, rng: np.random.Generator) -> None:
        # pymoo estimates the bounds on the parents (all of them, infeasible too), not on the
        # merged population
        assert self.arrays is not None
        if self.normalize:
            f = self.arrays.F
            self.survival_bounds = (f.min(axis=0), f.max(axis=0) + 1e-32)
        try:
            super()._advance_arrays(infills, rng)
        finally:
            self.survival_bounds = None

    def _select(
        self, pop: Pop, n_select: int, n_parents: int, rng: np.random.Generator
    ) -> np.ndarray:
        pairs = tournament_pairs(n_select, n_parents, len(pop), rng)
        return cv_and_dom_tournament(pop, pairs, rng).reshape(n_select, n_parents)
