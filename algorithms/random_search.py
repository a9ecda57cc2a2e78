"""Uniform random search: the floor every optimiser must beat.

Each iteration draws ``pop_size`` points uniformly in the bounds (from ``self.random_state``)
and evaluates them in one call; ``opt`` is the feasible non-dominated set of everything
evaluated (or, while nothing is feasible, the least-violating point).
"""

from __future__ import annotations

from typing import Any

from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.util.optimum import filter_optimum

from ._adapters import remaining_budget
from .population import check_pop_size


class RandomSearch(Algorithm):
    """Uniform random sampling in the box bounds with an unbounded non-dominated archive."""

    def __init__(self, pop_size: int = 100, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.pop_size = check_pop_size(pop_size)
        self.front = Population.empty()

    def _draw(self) -> Population:
        n = self.pop_size
        left = remaining_budget(self)
        if left is not None:
            n = max(1, min(n, left))
        xl, xu = self.problem.xl, self.problem.xu
        x = xl + self.random_state.random((n, self.problem.n_var)) * (xu - xl)
        return Population.new(X=x)

    def _initialize_infill(self) -> Population:
        return self._draw()

    def _infill(self) -> Population:
        return self._draw()

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        self._advance(infills)

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        merged = Population.merge(self.front, infills) if len(self.front) else infills
        best = filter_optimum(merged, least_infeasible=True)
        self.front = best if isinstance(best, Population) else Population.create(best)
        self.pop = infills

    def _set_optimum(self) -> None:
        self.opt = self.front
