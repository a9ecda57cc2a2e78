"""The ask/tell seam: what an outside optimiser provides and what it is told about the problem.

An optimiser is built once per run by a *maker*, ``make(space) -> AskTell``, from a
:class:`SearchSpace`; then, per generation, :class:`~algorithms.asktell.AskTellAlgorithm`
calls ``ask(n)``, evaluates the n rows in one ``evaluate`` call and calls ``tell`` with the
same rows in the same order. The optimiser keeps its own state (its pending candidates
among it); the adapter owns only the budget, the batch and the seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True, eq=False)
class SearchSpace:
    """What an ask/tell optimiser is told at the start of a run.

    ``xl``, ``xu``: (n_var,) finite bounds, every asked row must lie in [xl, xu];
    ``n_obj`` objectives, all minimised; ``n_ieq`` inequality constraints, g <= 0 feasible;
    ``batch``: the rows asked per generation (``pop_size``; the last ask may be smaller);
    ``budget``: the run's evaluation budget, or None when the termination is not
    ``("n_eval", B)``; ``seed``: an integer in [0, 2**31 - 1) drawn from the run's generator
    (``algorithm.random_state``), to seed the library with.
    """

    xl: np.ndarray
    xu: np.ndarray
    n_obj: int
    n_ieq: int
    batch: int
    budget: int | None
    seed: int

    @property
    def n_var(self) -> int:
        return len(self.xl)


@runtime_checkable
class AskTell(Protocol):
    """An optimiser with an ask/tell interface.

    ``ask(n)`` returns an (n, n_var) float array of points to evaluate, inside the bounds.
    ``tell(x, f, g)`` reports their evaluation: ``x`` (k, n_var) the rows asked, in the order
    asked (k = n), ``f`` (k, n_obj) objective values (minimised; a row may hold NaN or inf
    when the problem failed there), ``g`` (k, n_ieq) inequality constraint values (g <= 0
    feasible; n_ieq = 0 gives a (k, 0) array).
    """

    def ask(self, n: int) -> np.ndarray: ...

    def tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None: ...
