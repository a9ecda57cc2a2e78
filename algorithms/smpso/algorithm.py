"""SMPSO, the speed-constrained multi-objective PSO (Nebro et al., MCDM 2009), as a pymoo
``Algorithm`` working on arrays.

Per iteration, for the whole swarm at once:

1. one leader per particle from the crowding-distance archive by binary tournament (two
   distinct members at random; the larger crowding distance wins, the first on a tie);
2. per particle r1, r2 ~ U[0, 1], c1 ~ U[c1_min, c1_max], c2 ~ U[c2_min, c2_max] and the
   velocity v ← clamp_δ(χ(c1, c2) · (w·v + c1 r1 (pbest − x) + c2 r2 (leader − x))) with
   χ from :func:`~algorithms.smpso.config.constriction_coefficient` and δ = (xu − xl)/2;
3. x ← x + v; a coordinate past a bound is set to the bound and its velocity multiplied by −1;
4. polynomial mutation (η = 20, probability 1/n_var per variable) of the particles whose index
   is a multiple of 6;
5. one ``evaluate`` call for the swarm (cut to the budget's remainder on the last iteration);
6. personal bests under constrained dominance, then the archive update.

Constraints: Deb's constrained dominance (feasible first, then the smaller total violation,
then Pareto dominance), in the personal bests and in the leader archive (so once a feasible
point is found the archive holds only feasible ones); ``result().opt`` is its feasible part. All randomness
comes from ``self.random_state``, the generator pymoo seeds from the run's seed.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar

import numpy as np
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.mutation.pm import PM

from ..mopso.algorithm import constrained_dominates
from ..mopso.repository import crowding_distance
from ..mopso.swarm import SwarmAlgorithm
from ..native.evaluator import ArrayEvaluator
from ..native.operators import pm
from .config import SMPSOConfig
from .velocity import clamp_velocity, constriction_coefficient, velocity_limit


class CrowdingArchive:
    """Bounded leader archive under constrained dominance, filled one candidate at a time as
    jMetal's ``CrowdingDistanceArchive``: a candidate dominated by a member, or equal in every
    objective to one, is rejected; otherwise the members it dominates leave, it enters, and if
    the archive then exceeds ``capacity`` the member with the smallest crowding distance leaves
    (the extremes of each objective have infinite distance and stay).

    Offering the swarm one particle at a time matters: trimming the whole swarm's excess at once
    (up to 100 of 200 points by repeated smallest crowding distance) spreads the archive worse —
    measured on ZDT1, seeds 1–3: 0.8708 against 0.8718 one at a time (jMetalPy: 0.8718).

    Arrays: ``x`` (k, n_var), ``f`` (k, n_obj), ``g`` (k, n_constr), ``cv`` (k,) total
    violation (≤ 0 feasible); ``crowding`` (k,) of the current members.
    """

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.x = np.empty((0, 0))
        self.f = np.empty((0, 0))
        self.g = np.empty((0, 0))
        self.cv = np.empty(0)
        self.crowding = np.empty(0)

    def __len__(self) -> int:
        return len(self.cv)

    def update(self, x: np.ndarray, f: np.ndarray, g: np.ndarray, cv: np.ndarray) -> None:
        """Offer candidates (rows of x, f, g, cv), in row order."""
        if not len(self.cv):
            self.x, self.f = x[:0].copy(), f[:0].copy()
            self.g, self.cv = g[:0].copy(), cv[:0].copy()
        ax, af, ag, acv = self.x, self.f, self.g, self.cv
        for i in range(len(cv)):
            fi, ci = f[i : i + 1], cv[i : i + 1]
            if len(acv):
                if constrained_dominates(af, acv, fi, ci).any():
                    continue
                if np.all(af == fi, axis=1).any():
                    continue
                stay = ~constrained_dominates(fi, ci, af, acv)
                if not stay.all():
                    ax, af, ag, acv = ax[stay], af[stay], ag[stay], acv[stay]
            ax, af = np.vstack([ax, x[i : i + 1]]), np.vstack([af, fi])
            ag, acv = np.vstack([ag, g[i : i + 1]]), np.concatenate([acv, ci])
            if len(acv) > self.capacity:
                stay = np.ones(len(acv), dtype=bool)
                stay[int(np.argmin(crowding_distance(af)))] = False
                ax, af, ag, acv = ax[stay], af[stay], ag[stay], acv[stay]
        self.x, self.f, self.g, self.cv = ax, af, ag, acv
        self.crowding = crowding_distance(af)

    def select_leaders(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Indices (n,) of one leader per particle by binary tournament on crowding distance
        (with at most two members: the first)."""
        k = len(self)
        if k <= 2:
            return np.zeros(n, dtype=np.int64)
        a = rng.integers(0, k, size=n)
        b = (a + rng.integers(1, k, size=n)) % k  # a second member, distinct from a
        return np.where(self.crowding[a] >= self.crowding[b], a, b)


class SMPSO(SwarmAlgorithm):
    """SMPSO (see the module docstring).

    Parameters
    ----------
    config:
        :class:`SMPSOConfig` (default ``SMPSOConfig()``).
    options:
        pymoo's own keyword arguments (``termination``, ``seed``, ``verbose``, ...:
        :class:`~algorithms.native.evaluator.ArrayAlgorithm`).
    """

    #: which implementation produced a run (recorded with it): ours, not a port of jMetalPy's
    implementation: ClassVar[str] = "trajbench"

    def __init__(
        self,
        config: SMPSOConfig | None = None,
        **options: Any,
    ) -> None:
        super().__init__(**options)
        self.config = config if config is not None else SMPSOConfig()
        if not isinstance(self.config, SMPSOConfig):
            raise TypeError(f"config must be an SMPSOConfig, not {type(self.config).__name__}")
        self.leaders = CrowdingArchive(self.config.archive_size)
        self.x = np.empty((0, 0))
        self.velocity = np.empty((0, 0))
        self.pbest_x = np.empty((0, 0))
        self.pbest_f = np.empty((0, 0))
        self.pbest_cv = np.empty(0)
        self.delta = np.empty(0)
        self.mutation: PM | None = None
        #: seconds spent in the algorithm's own work (everything but evaluations)
        self.overhead_seconds = 0.0
        self._last_batch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._opt_of: np.ndarray | None = None

    # --- set-up ------------------------------------------------------------------------------
    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        if problem.xl is None or problem.xu is None:
            raise ValueError("SMPSO needs a problem with finite bounds xl, xu")
        self.delta = velocity_limit(problem.xl, problem.xu)
        self.mutation = PM(eta=self.config.mutation_eta, prob_var=1.0 / problem.n_var)

    def _initial_positions(self) -> np.ndarray:
        n, xl, xu = self.config.pop_size, self.problem.xl, self.problem.xu
        x = xl + self.random_state.random((n, self.problem.n_var)) * (xu - xl)
        remaining = self._remaining_budget()
        if remaining is not None and remaining < n:
            x = x[: max(remaining, 1)]
        return np.asarray(x, dtype=float)

    def _start(self, x: np.ndarray, f: np.ndarray, g: np.ndarray, cv: np.ndarray) -> None:
        self.x = x.copy()
        self.velocity = np.zeros_like(x)
        self.pbest_x, self.pbest_f, self.pbest_cv = x.copy(), f.copy(), cv.copy()
        self.leaders.update(x, f, g, cv)

    # --- one flight ----------------------------------------------------------------------------
    def _fly(self) -> np.ndarray:
        """The next positions of the swarm (k ≤ pop_size rows: those the budget allows)."""
        start = time.perf_counter()
        rng, cfg = self.random_state, self.config
        xl, xu = self.problem.xl, self.problem.xu
        x = self.x
        n = len(x)
        leaders = self.leaders.x[self.leaders.select_leaders(n, rng)]
        r1, r2 = rng.random((n, 1)), rng.random((n, 1))
        c1 = rng.uniform(cfg.c1_min, cfg.c1_max, size=(n, 1))
        c2 = rng.uniform(cfg.c2_min, cfg.c2_max, size=(n, 1))
        chi = constriction_coefficient(c1, c2)
        v = chi * (
            cfg.inertia * self.velocity + c1 * r1 * (self.pbest_x - x) + c2 * r2 * (leaders - x)
        )
        v = clamp_velocity(v, self.delta)
        new = x + v
        out = (new < xl) | (new > xu)
        new = np.minimum(np.maximum(new, xl), xu)
        v = np.where(out, -v, v)
        mutated = np.arange(n) % cfg.mutation_every == 0
        if mutated.any():
            assert self.mutation is not None
            new[mutated] = pm(self.mutation, self.problem, new[mutated], rng)
        remaining = self._remaining_budget()
        k = n if remaining is None else max(1, min(n, remaining))
        # particles beyond the budget do not fly this iteration: keep their old velocity
        v[k:] = self.velocity[k:]
        self.velocity = v
        self.overhead_seconds += time.perf_counter() - start
        return new[:k]

    def _absorb(
        self, x_new: np.ndarray, f_new: np.ndarray, g_new: np.ndarray, cv_new: np.ndarray
    ) -> None:
        """The evaluated positions update the swarm, the personal bests and the archive."""
        start = time.perf_counter()
        k = len(x_new)
        self.x[:k] = x_new
        old_wins = constrained_dominates(self.pbest_f[:k], self.pbest_cv[:k], f_new, cv_new)
        if self.config.pbest == "replace":
            replace = ~old_wins
        else:
            new_wins = constrained_dominates(f_new, cv_new, self.pbest_f[:k], self.pbest_cv[:k])
            replace = new_wins | (~old_wins & (self.random_state.random(k) < 0.5))
        idx = np.flatnonzero(replace)
        self.pbest_x[idx], self.pbest_f[idx], self.pbest_cv[idx] = (
            x_new[idx],
            f_new[idx],
            cv_new[idx],
        )
        self.leaders.update(x_new, f_new, g_new, cv_new)
        self.overhead_seconds += time.perf_counter() - start

    # --- pymoo's flow (any evaluator) ----------------------------------------------------------
    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        self.pop = infills
        self._start(*self._values(infills))

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        self.pop = infills
        self._absorb(*self._values(infills))

    # --- the array flow ------------------------------------------------------------------------
    def next(self) -> None:
        """One iteration: with an :class:`ArrayEvaluator` on arrays (fly, evaluate in one call,
        absorb), else pymoo's flow through Populations (the same draws in the same order)."""
        if not isinstance(self.evaluator, ArrayEvaluator):
            super().next()
            return
        if not getattr(self, "is_initialized", False):
            self._initialize()
            x = self._initial_positions()
            f, g, cv = self.evaluator.eval_arrays(self.problem, x)
            self.n_iter = 1
            self._start(x, f, g, cv)
            self.is_initialized = True
        else:
            x = self._fly()
            f, g, cv = self.evaluator.eval_arrays(self.problem, x)
            self._absorb(x, f, g, cv)
        self._last_batch = (x, f, g)
        self._post_advance()
        if self.termination.has_terminated():
            self.finalize()

    def _set_optimum(self) -> None:
        arc = self.leaders
        if self._opt_of is not arc.x:
            feasible = arc.cv <= 0
            self.opt = Population.new(X=arc.x[feasible], F=arc.f[feasible], G=arc.g[feasible])
            self._opt_of = arc.x
