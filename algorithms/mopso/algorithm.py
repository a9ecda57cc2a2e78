"""The paper's MOPSO (Liu et al. 2022, Eq. 26; Coello, Pulido & Lechuga 2004) as a pymoo
``Algorithm``.

Per iteration: one leader per particle by roulette over the repository's hypercubes, the
constricted velocity update V ← χ[V + C1 R1 (P_best − P) + C2 R2 (R[h] − P)], P ← P + V, the
bound rule (clip, reverse that velocity component), the 2004 mutation, one ``evaluate`` call for
the whole swarm, the personal-best rule under constrained dominance and the repository update.
All randomness comes from ``self.random_state``, the generator pymoo seeds in ``setup``.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.sampling import Sampling
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from ..native.evaluator import ArrayEvaluator
from .config import MOPSOConfig
from .repository import Repository
from .swarm import SwarmAlgorithm


def constrained_dominates(
    f_a: np.ndarray, cv_a: np.ndarray, f_b: np.ndarray, cv_b: np.ndarray
) -> np.ndarray:
    """Row-wise: does a dominate b under Deb's constrained dominance? (n,) bool.

    Feasible beats infeasible; of two infeasible the lower total violation wins; of two
    feasible, Pareto dominance (all ≤, one <) decides.
    """
    feas_a, feas_b = cv_a <= 0, cv_b <= 0
    pareto = np.all(f_a <= f_b, axis=1) & np.any(f_a < f_b, axis=1)
    return (feas_a & ~feas_b) | (~feas_a & ~feas_b & (cv_a < cv_b)) | (feas_a & feas_b & pareto)


class MOPSO(SwarmAlgorithm):
    """Multi-objective PSO with an adaptive-grid repository (see the module docstring).

    Parameters
    ----------
    config:
        :class:`MOPSOConfig` (default ``MOPSOConfig()``).
    sampling:
        Initial swarm: a pymoo ``Sampling`` or an (n_P, n_var) array (default: uniform in the
        bounds, drawn from ``self.random_state``).
    options:
        pymoo's own keyword arguments (``termination``, ``seed``, ``verbose``, ...:
        :class:`~algorithms.native.evaluator.ArrayAlgorithm`).
    """

    #: which implementation produced a run (recorded with it): ours, not a port of pymoo's
    implementation: ClassVar[str] = "trajbench"

    def __init__(
        self,
        config: MOPSOConfig | None = None,
        *,
        sampling: Sampling | np.ndarray | None = None,
        **options: Any,
    ) -> None:
        super().__init__(**options)
        self.config = config if config is not None else MOPSOConfig()
        if not isinstance(self.config, MOPSOConfig):
            raise TypeError(f"config must be a MOPSOConfig, not {type(self.config).__name__}")
        self.sampling = sampling if sampling is not None else FloatRandomSampling()
        self.repository = Repository(
            self.config.archive_size,
            self.config.divisions,
            self.config.grid_update,
            self.config.truncation,
        )
        self.x = np.empty((0, 0))
        self.velocity = np.empty((0, 0))
        self.pbest_x = np.empty((0, 0))
        self.pbest_f = np.empty((0, 0))
        self.pbest_cv = np.empty(0)
        self.horizon: int | None = None
        self.flights = 0
        #: seconds spent in the algorithm's own work (everything but evaluations)
        self.overhead_seconds = 0.0
        self._last_batch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._opt_of: np.ndarray | None = None

    # --- set-up ------------------------------------------------------------------------------
    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        if problem.xl is None or problem.xu is None:
            raise ValueError("MOPSO needs a problem with finite bounds xl, xu")
        self.horizon = self.config.max_iterations
        if self.horizon is None and isinstance(self.termination, MaximumFunctionCallTermination):
            budget = self.termination.n_max_evals
            self.horizon = max(1, math.ceil(budget / self.config.pop_size) - 1)
        if self.config.mutation and self.horizon is None:
            raise ValueError(
                "MOPSO's mutation schedule needs the number of iterations: terminate with "
                "('n_eval', B) or set MOPSOConfig(max_iterations=...)"
            )

    def _initial_positions(self) -> np.ndarray:
        n = self.config.pop_size
        remaining = self._remaining_budget()
        if isinstance(self.sampling, np.ndarray):
            x = np.asarray(self.sampling, dtype=float)
            if x.shape != (n, self.problem.n_var):
                raise ValueError(
                    f"initial swarm has shape {x.shape}; expected ({n}, {self.problem.n_var})"
                )
        else:
            x = self.sampling(self.problem, n, random_state=self.random_state).get("X")
        if remaining is not None and remaining < n:
            x = x[: max(remaining, 1)]
        return np.asarray(x, dtype=float)

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        self.pop = infills
        self._start(*self._values(infills), payload=_objects(infills))

    def _start(
        self,
        x: np.ndarray,
        f: np.ndarray,
        g: np.ndarray,
        cv: np.ndarray,
        payload: np.ndarray | None,
    ) -> None:
        self.x = x.copy()
        self.velocity = np.zeros_like(x)
        self.pbest_x, self.pbest_f, self.pbest_cv = x.copy(), f.copy(), cv.copy()
        self.repository.update(x, f, g, cv, self.random_state, payload=payload)

    # --- one flight ----------------------------------------------------------------------------
    def _fly(self) -> np.ndarray:
        """The next positions of the swarm (k ≤ n_P rows: those the budget still allows)."""
        start = time.perf_counter()
        rng = self.random_state
        cfg = self.config
        xl, xu = self.problem.xl, self.problem.xu
        x = self.x
        n, d = x.shape
        if cfg.leaders == "hypervolume":
            chosen = self.repository.select_leaders_by_contribution(n, rng)
        else:
            chosen = self.repository.select_leaders(n, rng, cfg.leader_fitness)
        leaders = self.repository.x[chosen]
        r1, r2 = rng.random((n, d)), rng.random((n, d))
        v = cfg.chi * (
            self.velocity + cfg.c1 * r1 * (self.pbest_x - x) + cfg.c2 * r2 * (leaders - x)
        )
        new = x + v
        low, high = new < xl, new > xu
        new = np.where(low, xl, np.where(high, xu, new))
        out = low | high
        if cfg.bound_velocity == "reverse":
            v = np.where(out, -v, v)
        elif cfg.bound_velocity == "zero":
            v = np.where(out, 0.0, v)
        self.flights += 1
        if cfg.mutation:
            new = self._mutate(new, rng)
        remaining = self._remaining_budget()
        k = n if remaining is None else max(1, min(n, remaining))
        # particles beyond the budget do not fly this iteration: keep their old velocity
        v[k:] = self.velocity[k:]
        self.velocity = v
        self.overhead_seconds += time.perf_counter() - start
        return new[:k]

    def _mutate(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """2004 mutation: with probability p = (1 − g/G)^(5/r) a particle has one random
        dimension re-drawn uniformly within ± p·(xu − xl) of its value, clipped to the bounds."""
        assert self.horizon is not None
        frac = min(self.flights / self.horizon, 1.0)
        p = (1.0 - frac) ** (5.0 / self.config.mutation_rate)
        n, d = x.shape
        hit = rng.random(n) < p
        dims = rng.integers(0, d, size=(n,))
        u = rng.random((n,))
        if not hit.any():
            return x
        xl, xu = self.problem.xl, self.problem.xu
        rows = np.flatnonzero(hit)
        cols = dims[rows]
        width = p * (xu[cols] - xl[cols])
        lo = np.maximum(x[rows, cols] - width, xl[cols])
        hi = np.minimum(x[rows, cols] + width, xu[cols])
        out = x.copy()
        out[rows, cols] = lo + u[rows] * (hi - lo)
        return out

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        self.pop = infills
        self._absorb(*self._values(infills), payload=_objects(infills))

    def _absorb(
        self,
        x_new: np.ndarray,
        f_new: np.ndarray,
        g_new: np.ndarray,
        cv_new: np.ndarray,
        payload: np.ndarray | None,
    ) -> None:
        """The evaluated positions update the swarm, the personal bests and the repository."""
        start = time.perf_counter()
        rng = self.random_state
        k = len(x_new)
        self.x[:k] = x_new
        # personal best: replace if the new position dominates, keep if dominated, else coin
        old_wins = constrained_dominates(self.pbest_f[:k], self.pbest_cv[:k], f_new, cv_new)
        new_wins = constrained_dominates(f_new, cv_new, self.pbest_f[:k], self.pbest_cv[:k])
        coin = rng.random(k) < 0.5
        replace = new_wins | (~old_wins & coin)
        idx = np.flatnonzero(replace)
        self.pbest_x[idx], self.pbest_f[idx], self.pbest_cv[idx] = (
            x_new[idx],
            f_new[idx],
            cv_new[idx],
        )
        self.repository.update(x_new, f_new, g_new, cv_new, rng, payload=payload)
        self.overhead_seconds += time.perf_counter() - start

    # --- the array flow ------------------------------------------------------------------------
    def next(self) -> None:
        """One iteration: with an :class:`ArrayEvaluator` on arrays (fly, evaluate in one
        call, absorb), else pymoo's flow through Populations. Both draw the same random
        numbers in the same order."""
        if not isinstance(self.evaluator, ArrayEvaluator):
            super().next()
            return
        if not getattr(self, "is_initialized", False):
            self._initialize()
            x = self._initial_positions()
            f, g, cv = self.evaluator.eval_arrays(self.problem, x)
            self.n_iter = 1
            self._start(x, f, g, cv, payload=None)
            self.is_initialized = True
        else:
            x = self._fly()
            f, g, cv = self.evaluator.eval_arrays(self.problem, x)
            self._absorb(x, f, g, cv, payload=None)
        self._last_batch = (x, f, g)
        self._post_advance()
        if self.termination.has_terminated():
            self.finalize()

    # --- result --------------------------------------------------------------------------------
    def _set_optimum(self) -> None:
        repo = self.repository
        if len(repo.payload) and repo.payload[0] is None:
            # the array flow: Individuals only for the members, rebuilt when they change
            if self._opt_of is not repo.x:
                self.opt = Population.new(X=repo.x, F=repo.f, G=repo.g)
                self._opt_of = repo.x
            return
        # pymoo's flow: the repository carries the evaluated Individual objects
        self.opt = repo.payload.view(Population)


def _objects(pop: Population) -> np.ndarray:
    """The Individual objects of ``pop`` as a plain object array (k,)."""
    out = np.empty(len(pop), dtype=object)
    out[:] = list(pop)
    return out
