"""Small mixins that make pymoo's algorithms comparable under one contract:

* :class:`BudgetedGA` — a generation never evaluates past an ``("n_eval", B)`` budget: the
  last generation produces only the offspring that are left (genetic algorithms, MOEA/D).
* :class:`WholeIterations` — for algorithms whose generation cannot be cut (their state
  assumes a full swarm): stop before a generation that would overrun the budget.
* :class:`FeasibleFront` — ``opt`` is always the feasible non-dominated subset of what the
  algorithm reports (or empty), so an infeasible point is never part of a front.
* :class:`LazyReferenceDirections` — Das–Dennis directions derived from ``pop_size`` and the
  problem's number of objectives at set-up time.
"""

from __future__ import annotations

from math import comb
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.population import Population
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.util.ref_dirs import get_reference_directions


def remaining_budget(algorithm: Any) -> int | None:
    """Evaluations left under an ``("n_eval", B)`` termination, else ``None``."""
    term = algorithm.termination
    if isinstance(term, MaximumFunctionCallTermination):
        return int(term.n_max_evals - algorithm.evaluator.n_eval)
    return None


def das_dennis_partitions(n_obj: int, max_points: int) -> int:
    """Largest H with C(H + m − 1, m − 1) ≤ max_points Das–Dennis points (at least 1)."""
    h = 1
    while comb(h + 1 + n_obj - 1, n_obj - 1) <= max_points:
        h += 1
    return h


def das_dennis(n_obj: int, max_points: int) -> np.ndarray:
    """The largest Das–Dennis lattice of at most ``max_points`` directions, (k, n_obj)."""
    return get_reference_directions(
        "das-dennis", n_obj, n_partitions=das_dennis_partitions(n_obj, max_points)
    )


def feasible_nondominated(pop: Population | None) -> Population:
    """Feasible, non-dominated, duplicate-free members of ``pop`` (possibly empty)."""
    if pop is None or len(pop) == 0:
        return Population.empty()
    cv = np.asarray(pop.get("CV"), dtype=float).reshape(-1)
    feas = np.flatnonzero(cv <= 0)
    if len(feas) == 0:
        return Population.empty()
    f = np.asarray(pop.get("F"), dtype=float)[feas]
    return pop[feas[is_nondominated(f)]]


class FeasibleFront:
    """Mixin: restrict ``opt`` to the feasible non-dominated points the algorithm reported."""

    def _set_optimum(self, **kwargs: Any) -> None:
        super()._set_optimum(**kwargs)  # type: ignore[misc]
        self.opt = feasible_nondominated(self.opt)  # type: ignore[has-type]


class BudgetedGA:
    """Mixin for pymoo algorithms that produce ``self.n_offsprings`` per generation: the last
    generation is cut to the evaluations the ``("n_eval", B)`` budget has left, so a run never
    evaluates past it (the contract of :mod:`algorithms.testing`). Put it first among the
    bases: ``class MyNSGA2(BudgetedGA, NSGA2): ...``."""

    def _infill(self) -> Any:
        full = self.n_offsprings  # type: ignore[has-type]
        left = remaining_budget(self)
        if left is not None and 0 < left < full:
            self.n_offsprings = left
            try:
                return super()._infill()  # type: ignore[misc]
            finally:
                self.n_offsprings = full
        return super()._infill()  # type: ignore[misc]


class WholeIterations:
    """Mixin: do not start an iteration of ``pop_size`` evaluations that would overrun."""

    def has_next(self) -> bool:
        left = remaining_budget(self)
        if left is not None and self.is_initialized and left < self.pop_size:  # type: ignore[attr-defined]
            return False
        return bool(super().has_next())  # type: ignore[misc]


class LazyReferenceDirections:
    """Mixin: (re)build the reference directions for the problem's number of objectives."""

    _ref_dir_budget: int
    ref_dirs: np.ndarray | None

    def _rebuild_ref_dirs(self, n_obj: int) -> None:
        raise NotImplementedError

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        dirs = getattr(self, "ref_dirs", None)
        if dirs is None or dirs.shape[1] != problem.n_obj:
            self._rebuild_ref_dirs(problem.n_obj)
        super()._setup(problem, **kwargs)  # type: ignore[misc]
