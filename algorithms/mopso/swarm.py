"""What every array-native swarm of the project shares (our MOPSO, SMPSO): the budget left,
the arrays of an evaluated Population, the Population glue of pymoo's flow and the result.

A subclass provides ``_initial_positions()`` (k, n_var) and ``_fly()`` (the next positions).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.population import Population
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from ..native.evaluator import ArrayAlgorithm


class SwarmAlgorithm(ArrayAlgorithm):
    """The shared part of the project's swarms (see the module docstring)."""

    _last_batch: tuple[np.ndarray, np.ndarray, np.ndarray] | None

    def _initial_positions(self) -> np.ndarray:
        raise NotImplementedError

    def _fly(self) -> np.ndarray:
        raise NotImplementedError

    def _remaining_budget(self) -> int | None:
        """Evaluations left under an ``("n_eval", B)`` termination, else None."""
        if isinstance(self.termination, MaximumFunctionCallTermination):
            return int(self.termination.n_max_evals - self.evaluator.n_eval)
        return None

    @staticmethod
    def _values(pop: Population) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(X, F, G, CV) read from an evaluated Population (pymoo's flow)."""
        x, f, cv = pop.get("X", "F", "CV")
        g = pop.get("G")
        if g is None or (isinstance(g, np.ndarray) and g.size == 0):
            g = np.zeros((len(x), 0))
        return (
            np.asarray(x, dtype=float),
            np.asarray(f, dtype=float),
            np.asarray(g, dtype=float).reshape(len(x), -1),
            np.asarray(cv, dtype=float).reshape(-1),
        )

    def _initialize_infill(self) -> Population:
        return Population.new(X=self._initial_positions())

    def _infill(self) -> Population:
        return Population.new(X=self._fly())

    def result(self) -> Any:
        if self._last_batch is not None and not len(self.pop):  # type: ignore[has-type]
            x, f, g = self._last_batch  # pymoo's res.pop: the last evaluated batch
            self.pop = Population.new(X=x, F=f, G=g)
        return super().result()
