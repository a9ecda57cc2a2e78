"""CMOPSO on arrays: :class:`algorithms._peers.CMOPSO` (pymoo 0.6.2's ``CMOPSO`` with our
seeded elite-archive truncation, ``WholeIterations`` and ``FeasibleFront``) with the same
random draws, so a run equals the reference's for the same seed.

The reference's flow, which this module follows step by step:

* the first swarm is a sample; its velocities are uniform in [0, v_max);
* the elite archive is pymoo's ``MultiObjectiveArchive.add``: the feasible first front of
  archive + particles (or the least violation), exact duplicates of X removed; above
  ``pop_size`` members it is cut to ``elite_size`` by tournaments of three on crowding
  distance (with pymoo's ``Survival.do`` feasibility split);
* a move: each particle learns from the winner of a binary tournament of elites, the one at
  the smaller angle to it (``cmopso_equation``); polynomial mutation (probability 0.5 per
  particle), clamped to the bounds;
* the swarm is SPEA2's environmental selection of the old and the new particles (the
  survival of :mod:`.spea2`, on raw objectives: pymoo's ``SPEA2Survival(normalize=False)``);
  ``opt`` its feasible non-dominated members.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
from pymoo.core.problem import Problem
from pymoo.operators.mutation.pm import PolynomialMutation
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function

from .._adapters import WholeIterations
from .ga import ArrayGA, ArraySurvival, mutation_arrays
from .mopso_cd import _concat, archive_rows, crowding_tournaments
from .operators import _clamp
from .pop import Pop
from .spea2 import SPEA2Survival


class CrowdingTournamentSurvival(ArraySurvival):
    """pymoo's ``CrowdingDistanceTournamentSurvival`` (tournaments of three) on arrays."""

    def __init__(self) -> None:
        self._cd = get_crowding_function("cd")

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        return pop.take(crowding_tournaments(self._cd.do(pop.F), n_survive, rng))


def winners_by_angle(elites: np.ndarray, x: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``cmopso_equation``'s tournaments: for each particle (row of ``x``) the elite of the
    pair ``idx`` (n, 2) at the smaller angle to it, the first on a tie, (n,).

    The norms and dot products are pymoo's ``np.linalg.norm`` / ``np.dot`` of one vector
    pair at a time; a stack of (1, k) × (k, 1) products is computed by the same BLAS dot,
    so the angles are equal bit for bit."""
    a, b = elites[idx[:, 0]], elites[idx[:, 1]]
    u = x / (_norm(x) + 1e-6)[:, None]
    first = _angle(a, u)
    second = _angle(b, u)
    return np.where(second < first, idx[:, 1], idx[:, 0])


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a[:, None, :] @ b[:, :, None]).reshape(-1)


def _norm(a: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(a, a))


def _angle(v: np.ndarray, u: np.ndarray) -> np.ndarray:
    v = v / (_norm(v) + 1e-6)[:, None]
    return np.arccos(np.clip(_dot(v, u), -1.0, 1.0))


class CMOPSO(WholeIterations, ArrayGA):
    """``CMOPSO(pop_size, max_velocity_rate, elite_size, initial_velocity, mutation_rate)``
    on arrays (pymoo's parameters and defaults; the sampling is pymoo's random sampling, the
    repair its clamping to the bounds). ``pop`` is the swarm, ``opt`` its feasible
    non-dominated members."""

    def __init__(
        self,
        pop_size: int = 100,
        max_velocity_rate: float = 0.2,
        elite_size: int = 10,
        initial_velocity: str = "random",
        mutation_rate: float = 0.5,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            pop_size,
            SPEA2Survival(normalize=False),
            mutation=PolynomialMutation(prob=mutation_rate),
            eliminate_duplicates=False,
            **kwargs,
        )
        if initial_velocity not in ("random", "zero"):
            raise ValueError(f"initial_velocity={initial_velocity!r}: 'random' or 'zero'")
        self.max_velocity_rate = max_velocity_rate
        self.elite_size = elite_size
        self.initial_velocity = initial_velocity
        self.truncation = CrowdingTournamentSurvival()
        self.v_max: np.ndarray = np.empty(0)  # set with the problem
        #: the elite archive (pymoo's ``self.elites``)
        self.elites: Pop | None = None
        self._velocities: np.ndarray | None = None

    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        self.v_max = self.max_velocity_rate * (problem.xu - problem.xl)
        self.elites = None

    def _initialize_arrays(self, infills: Pop, rng: np.random.Generator) -> None:
        n_var = self.problem.n_var
        if self.initial_velocity == "random":
            v = rng.random((len(infills), n_var)) * self.v_max[None, :]
        else:
            v = np.zeros((len(infills), n_var))
        infills.data["V"] = v
        self._add_elites(infills, rng)

    def _offspring(self, rng: np.random.Generator) -> np.ndarray | None:
        """pymoo's ``_infill``: the new positions (pop_size, n_var); their velocities are kept
        for :meth:`_advance_arrays`."""
        swarm, elites = self.arrays, self.elites
        assert swarm is not None and elites is not None
        x, v = swarm.X, swarm.data["V"]
        # pymoo's ``choice(range(len(L)))`` twice per particle: these bounded draws
        idx = rng.integers(0, len(elites), size=(len(x), 2))
        winners = elites.X[winners_by_angle(elites.X, x, idx)]
        r1 = rng.random(x.shape)
        r2 = rng.random(x.shape)
        vp = _clamp(r1 * v + r2 * (winners - x), -self.v_max, self.v_max)
        xp = mutation_arrays(self.mutation, self.problem, x + vp, rng)
        self._velocities = vp
        return _clamp(xp, self.problem.xl, self.problem.xu)

    def _advance_arrays(self, infills: Pop | None, rng: np.random.Generator) -> None:
        swarm = self.arrays
        assert infills is not None and swarm is not None and self._velocities is not None
        infills.data["V"] = self._velocities
        particles = Pop.merge(swarm, infills)
        self._add_elites(particles, rng)
        self.arrays = self.survival.do(self.problem, particles, self.pop_size, rng, self)

    def _add_elites(self, sols: Pop, rng: np.random.Generator) -> None:
        """pymoo's ``MultiObjectiveArchive.add(sols)`` on :attr:`elites` (maximum
        ``pop_size``, cut to ``elite_size`` by the seeded tournament survival)."""
        archive = self.elites
        sols = dataclasses.replace(sols, data={})
        merged = sols if archive is None or len(archive) == 0 else _concat([archive, sols])
        opt = merged.take(archive_rows(merged))
        if self.pop_size and len(opt) > self.pop_size:
            k = min(self.pop_size, self.elite_size)
            opt = self.truncation.do(self.problem, opt, k, rng, self)
        self.elites = opt
