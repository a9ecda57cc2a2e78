""":class:`AskTellAlgorithm`: any ask/tell optimiser as a pymoo ``Algorithm``.

Per generation: ask a batch of ``pop_size`` rows (fewer at the end, so that a run never
evaluates more than its ``("n_eval", B)`` budget), check them (shape, finite, inside the
bounds), evaluate them in one ``evaluate`` call (the SIMD evaluator stays saturated) and tell
F and G back. ``result().opt`` is the feasible non-dominated set of everything evaluated;
``res.pop`` the last batch.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from ..bounds import outside_bounds
from ..native.evaluator import ArrayAlgorithm, ArrayEvaluator, constraint_violation
from ..population import check_pop_size
from .protocol import AskTell, SearchSpace

Maker = Callable[[SearchSpace], AskTell]


class OptimizerOutputError(ValueError):
    """An ask/tell optimiser returned rows that cannot be evaluated (wrong shape, NaN,
    outside the bounds); the message names the optimiser and the value."""


class AskTellAlgorithm(ArrayAlgorithm):
    """Wraps an ask/tell optimiser (see :mod:`algorithms.asktell.protocol`) as a pymoo
    ``Algorithm``.

    Parameters
    ----------
    make:
        ``make(space: SearchSpace) -> AskTell``, called once per run at the first generation
        (so the fresh algorithm holds no library state and pickles if ``make`` does: a
        module-level class or function, or a ``functools.partial`` of one).
    pop_size:
        rows asked per generation (the last generation asks what the budget has left).
    name:
        the optimiser's name in error messages (default: ``make``'s qualified name).
    implementation:
        what produced the run, recorded with it (e.g. ``"optuna 5.1.0"``); default ``name``.
    options:
        pymoo's own keyword arguments (``termination``, ``seed``, ``verbose``, ...:
        :class:`~algorithms.native.evaluator.ArrayAlgorithm`).
    """

    def __init__(
        self,
        make: Maker,
        *,
        pop_size: int = 100,
        name: str | None = None,
        implementation: str | None = None,
        **options: Any,
    ) -> None:
        if not callable(make):
            raise TypeError(
                f"make={make!r} is not callable; pass a function or class taking a SearchSpace "
                "and returning an object with ask(n) and tell(x, f, g)"
            )
        size = check_pop_size(pop_size)
        super().__init__(**options)
        self.make = make
        self.pop_size = size
        self.name = name or getattr(make, "__qualname__", None) or repr(make)
        self.implementation = implementation or self.name
        self.optimizer: AskTell | None = None
        #: seconds in the optimiser's ask and tell (its own time, without the evaluations)
        self.overhead_seconds = 0.0
        self.front: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._last_batch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._opt_of: Any = False  # the front opt was made from (False: none yet)

    # --- set-up ------------------------------------------------------------------------------
    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        for side in ("xl", "xu"):
            bound = getattr(problem, side)
            if bound is None or not np.all(np.isfinite(np.asarray(bound, dtype=float))):
                raise ValueError(
                    f"{self.name}: an ask/tell optimiser needs finite bounds; problem "
                    f"{type(problem).__name__} has {side} = {bound!r}"
                )
        if getattr(problem, "n_eq_constr", 0):
            raise ValueError(
                f"{self.name}: equality constraints (problem {type(problem).__name__} has "
                f"{problem.n_eq_constr}) are not supported; state them as two inequalities"
            )

    def _remaining_budget(self) -> int | None:
        """Evaluations left under an ``("n_eval", B)`` termination, else None."""
        if isinstance(self.termination, MaximumFunctionCallTermination):
            return int(self.termination.n_max_evals - self.evaluator.n_eval)
        return None

    def _start_optimizer(self) -> None:
        problem = self.problem
        space = SearchSpace(
            xl=np.asarray(problem.xl, dtype=float).copy(),
            xu=np.asarray(problem.xu, dtype=float).copy(),
            n_obj=int(problem.n_obj),
            n_ieq=int(problem.n_ieq_constr),
            batch=self.pop_size,
            budget=self._remaining_budget(),
            # one draw of the run's generator: the same seed gives the same library seed
            seed=int(self.random_state.integers(0, 2**31 - 1)),
        )
        start = time.perf_counter()
        self.optimizer = self.make(space)
        self.overhead_seconds += time.perf_counter() - start

    # --- ask, check, tell ----------------------------------------------------------------------
    def _ask(self) -> np.ndarray:
        """The next batch (k, n_var), k = pop_size or what the budget has left."""
        if self.optimizer is None:
            self._start_optimizer()
        assert self.optimizer is not None
        left = self._remaining_budget()
        k = self.pop_size if left is None else max(1, min(self.pop_size, left))
        start = time.perf_counter()
        raw = self.optimizer.ask(k)
        self.overhead_seconds += time.perf_counter() - start
        return self._checked(raw, k)

    def _checked(self, raw: Any, k: int) -> np.ndarray:
        problem = self.problem
        n_var = int(problem.n_var)
        who = f"ask/tell optimiser {self.name!r}"
        try:
            x = np.array(raw, dtype=float)
        except (TypeError, ValueError) as exc:
            raise OptimizerOutputError(
                f"{who}: ask({k}) returned {type(raw).__name__} that is not a float array "
                f"({exc}); it must return an array of shape ({k}, {n_var})"
            ) from None
        if x.shape != (k, n_var):
            raise OptimizerOutputError(
                f"{who}: ask({k}) returned an array of shape {x.shape}; it must be ({k}, {n_var}) "
                "(one row per point, one column per variable)"
            )
        bad = ~np.isfinite(x)
        if bad.any():
            row, col = (int(v) for v in np.argwhere(bad)[0])
            raise OptimizerOutputError(
                f"{who}: ask({k}) returned x[{row}, {col}] = {float(x[row, col])!r}; every value must "
                "be finite"
            )
        xl = np.asarray(problem.xl, dtype=float)
        xu = np.asarray(problem.xu, dtype=float)
        outside = outside_bounds(x, xl, xu)
        if outside.any():
            row, col = (int(v) for v in np.argwhere(outside)[0])
            raise OptimizerOutputError(
                f"{who}: ask({k}) returned x[{row}, {col}] = {float(x[row, col])!r} outside its bounds "
                f"[{float(xl[col])!r}, {float(xu[col])!r}] ({int(outside.any(axis=1).sum())} of {k} rows "
                "outside); the optimiser must sample inside [xl, xu]"
            )
        # within the slack (the library's float arithmetic): onto the bound
        return np.minimum(np.maximum(x, xl), xu)

    def _tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray, cv: np.ndarray) -> None:
        assert self.optimizer is not None
        start = time.perf_counter()
        self.optimizer.tell(x.copy(), f.copy(), g.copy())
        self._archive(x, f, g, cv)
        self._last_batch = (x, f, g)
        self.overhead_seconds += time.perf_counter() - start

    def _archive(self, x: np.ndarray, f: np.ndarray, g: np.ndarray, cv: np.ndarray) -> None:
        """Keep the feasible non-dominated points of everything evaluated (first of equals)."""
        keep = (cv <= 0) & np.isfinite(f).all(axis=1)
        if not keep.any():
            return
        x, f, g = x[keep], f[keep], g[keep]
        if self.front is not None:
            x = np.vstack([self.front[0], x])
            f = np.vstack([self.front[1], f])
            g = np.vstack([self.front[2], g])
        rows = is_nondominated(f, keep_weakly=False) if f.shape[1] > 1 else _best(f)
        self.front = (x[rows], f[rows], g[rows])

    # --- pymoo's flow (any evaluator) ----------------------------------------------------------
    def _initialize_infill(self) -> Population:
        return Population.new(X=self._ask())

    def _infill(self) -> Population:
        return Population.new(X=self._ask())

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        self._advance(infills)

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        self.pop = infills
        x, f, g = (np.asarray(v, dtype=float) for v in infills.get("X", "F", "G"))
        g = g.reshape(len(x), -1) if g.size else np.zeros((len(x), 0))
        self._tell(x, f.reshape(len(x), -1), g, constraint_violation(g))

    # --- the array flow ------------------------------------------------------------------------
    def next(self) -> None:
        """One generation on arrays with an :class:`ArrayEvaluator` (ask, one evaluate call,
        tell), else pymoo's flow through Populations."""
        if not isinstance(self.evaluator, ArrayEvaluator):
            super().next()
            return
        if not getattr(self, "is_initialized", False):
            self._initialize()
            self.is_initialized = True
        x = self._ask()
        f, g, cv = self.evaluator.eval_arrays(self.problem, x)
        self._tell(x, f, g, cv)
        self._post_advance()
        if self.termination.has_terminated():
            self.finalize()

    def _set_optimum(self) -> None:
        if self._opt_of is self.front:
            return
        self._opt_of = self.front
        if self.front is None:
            self.opt = Population.new()
        else:
            x, f, g = self.front
            self.opt = Population.new(X=x, F=f, G=g)

    def result(self) -> Any:
        if self._last_batch is not None and not len(self.pop):
            x, f, g = self._last_batch  # pymoo's res.pop: the last evaluated batch
            self.pop = Population.new(X=x, F=f, G=g)
        return super().result()


def _best(f: np.ndarray) -> np.ndarray:
    """Index array of the first minimum of a single objective f (k, 1)."""
    return np.array([int(np.argmin(f[:, 0]))])
