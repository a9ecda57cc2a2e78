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
from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.evaluator import Evaluator
from pymoo.core.individual import Individual
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.sampling import Sampling
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.termination.max_eval import MaximumFunctionCallTermination

from .config import MOPSOConfig
from .repository import Repository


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


class ArrayEvaluator(Evaluator):
    """pymoo's ``Evaluator`` that also keeps the arrays of the batch it evaluated last.

    The swarm lives in arrays; reading F, G and CV back from 1000 ``Individual`` objects cost
    7.8 ms per iteration at n_P = 1000 (``Population.get`` and the per-individual CV), more
    than the MOPSO's own arithmetic. ``batch`` is (the evaluated Individuals, X, F, G).
    """

    def __init__(self) -> None:
        super().__init__()
        self.batch: tuple[Population, np.ndarray, np.ndarray, np.ndarray] | None = None

    def _eval(
        self, problem: Problem, pop: Population, evaluate_values_of: Any, **kwargs: Any
    ) -> None:
        x = pop.get("X")
        out = problem.evaluate(
            x, return_values_of=evaluate_values_of, return_as_dictionary=True, **kwargs
        )
        for key, value in out.items():
            if value is not None:
                pop.set(key, value)
        pop.apply(lambda ind: ind.evaluated.update(out.keys()))
        h = out.get("H")
        if h is not None and np.size(h):  # equality constraints: leave CV to pymoo
            self.batch = None
            return
        g = out.get("G")
        f = np.asarray(out["F"], dtype=float)
        g = np.zeros((len(x), 0)) if g is None else np.asarray(g, dtype=float).reshape(len(x), -1)
        self.batch = (pop, np.asarray(x, dtype=float), f, g)


def _cv_of(g: np.ndarray) -> np.ndarray | None:
    """pymoo's constraint violation of each row of G (n, k), vectorised, or None when pymoo's
    configuration is not its default (then the Individuals compute it)."""
    config = Individual.default_config()
    ieq = config["cv_ieq"]
    if ieq != {"scale": None, "eps": 0.0, "pow": None, "func": np.sum}:
        return None
    if g.shape[1] == 0:
        return np.zeros(len(g))
    # as pymoo: sum of max(0, g_j) per row, plus the (empty) equality part 0.0
    return np.sum(np.maximum(0.0, g), axis=1) + 0.0


class MOPSO(Algorithm):
    """Multi-objective PSO with an adaptive-grid repository (see the module docstring).

    Parameters
    ----------
    config:
        :class:`MOPSOConfig` (default ``MOPSOConfig()``).
    sampling:
        Initial swarm: a pymoo ``Sampling`` or an (n_P, n_var) array (default: uniform in the
        bounds, drawn from ``self.random_state``).
    termination, seed, verbose, callback, save_history, output, display:
        As for any pymoo algorithm (``minimize`` passes them too).
    """

    def __init__(
        self,
        config: MOPSOConfig | None = None,
        *,
        sampling: Sampling | np.ndarray | None = None,
        termination: Any = None,
        seed: int | None = None,
        verbose: bool = False,
        callback: Any = None,
        save_history: bool = False,
        output: Any = None,
        display: Any = None,
    ) -> None:
        super().__init__(
            termination=termination,
            seed=seed,
            verbose=verbose,
            callback=callback,
            save_history=save_history,
            output=output,
            display=display,
            evaluator=ArrayEvaluator(),
        )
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

    def _remaining_budget(self) -> int | None:
        if isinstance(self.termination, MaximumFunctionCallTermination):
            return int(self.termination.n_max_evals - self.evaluator.n_eval)
        return None

    def _initialize_infill(self) -> Population:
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
        return Population.new(X=x)

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        x, f, g, cv = self._values(infills)
        self.pop = infills
        self.x = x.copy()
        self.velocity = np.zeros_like(x)
        self.pbest_x, self.pbest_f, self.pbest_cv = x.copy(), f.copy(), cv.copy()
        self.repository.update(x, f, g, cv, self.random_state, payload=_objects(infills))

    def _values(self, pop: Population) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(X, F, G, CV) of an evaluated batch: from the evaluator's arrays when it evaluated
        exactly these Individuals, else read from them."""
        batch = getattr(self.evaluator, "batch", None)
        if batch is not None and len(batch[0]) == len(pop):
            evaluated, x, f, g = batch
            if all(a is b for a, b in zip(evaluated, pop, strict=True)):
                cv = _cv_of(g)
                if cv is not None:
                    return x, f, g, cv
        return self._read_values(pop)

    @staticmethod
    def _read_values(pop: Population) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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

    # --- one flight ----------------------------------------------------------------------------
    def _infill(self) -> Population:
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
        return Population.new(X=new[:k])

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
        start = time.perf_counter()
        rng = self.random_state
        x_new, f_new, g_new, cv_new = self._values(infills)
        k = len(x_new)
        # the swarm's state lives in arrays; pymoo's ``pop`` is the last evaluated batch
        self.x[:k] = x_new
        self.pop = infills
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
        self.repository.update(x_new, f_new, g_new, cv_new, rng, payload=_objects(infills))
        self.overhead_seconds += time.perf_counter() - start

    # --- result --------------------------------------------------------------------------------
    def _set_optimum(self) -> None:
        # the repository carries the evaluated Individual objects, so this is a cheap view
        self.opt = self.repository.payload.view(Population)


def _objects(pop: Population) -> np.ndarray:
    """The Individual objects of ``pop`` as a plain object array (k,)."""
    out = np.empty(len(pop), dtype=object)
    out[:] = list(pop)
    return out
