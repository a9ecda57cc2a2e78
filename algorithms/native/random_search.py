"""Uniform random search on arrays: :class:`algorithms.random_search.RandomSearch` with the
same draws and the same archive, so a run equals the reference's for the same seed.

The reference merges its archive with each batch into a Population and filters it with
pymoo's ``filter_optimum``, whose non-dominated sorting ranks every front of the merge; here
the archive stays as arrays and only its first front is computed (``is_nondominated`` keeping
duplicates, which selects the rows pymoo's rank 0 selects, in the same order).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from moocore import is_nondominated

from ..population import check_pop_size
from .ga import ArrayGA, ArraySurvival
from .pop import Pop


class _NoSurvival(ArraySurvival):
    """Random search keeps no population between iterations."""


class RandomSearch(ArrayGA):
    """``RandomSearch(pop_size)`` on arrays: ``pop_size`` uniform points per iteration (fewer
    in the last one if the evaluation budget ends there), ``pop`` the last batch and ``opt``
    the feasible non-dominated set of everything evaluated, or the least-violating point while
    nothing is feasible."""

    def __init__(self, pop_size: int = 100, **kwargs: Any) -> None:
        super().__init__(
            check_pop_size(pop_size), _NoSurvival(), eliminate_duplicates=False, **kwargs
        )
        self.front: Pop | None = None

    def _reported_source(self) -> Pop | None:
        return self.front

    def _reported(self, source: Pop) -> Pop:
        """The archive itself."""
        return source

    def _draw(self, rng: np.random.Generator) -> np.ndarray:
        """(n, n_var) uniform positions in the bounds."""
        n = self.pop_size
        left = self._remaining_budget()
        if left is not None:
            n = max(1, min(n, left))
        xl, xu = self.problem.xl, self.problem.xu
        return xl + rng.random((n, self.problem.n_var)) * (xu - xl)

    def _initial_x(self, rng: np.random.Generator) -> np.ndarray:
        return self._draw(rng)

    def _offspring(self, rng: np.random.Generator) -> np.ndarray | None:
        return self._draw(rng)

    def _initialize_arrays(self, infills: Pop, rng: np.random.Generator) -> None:
        self._archive(infills)

    def _advance_arrays(self, infills: Pop | None, rng: np.random.Generator) -> None:
        assert infills is not None
        self.arrays = infills
        self._archive(infills)

    def _archive(self, infills: Pop) -> None:
        """pymoo's ``filter_optimum(front + infills, least_infeasible=True)``."""
        merged = (
            infills
            if self.front is None or len(self.front) == 0
            else Pop.merge(self.front, infills)
        )
        feasible = np.flatnonzero(merged.feasible)
        if len(feasible) == 0:
            self.front = merged.take([int(np.argmin(merged.CV))])
            return
        f = merged.F[feasible]
        if f.shape[1] > 1:
            rows = feasible[is_nondominated(f.astype(float), keep_weakly=True)]
        else:
            rows = feasible[[int(np.argmin(f[:, 0]))]]
        self.front = merged.take(rows)
