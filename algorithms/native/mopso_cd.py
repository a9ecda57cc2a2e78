"""MOPSO-CD on arrays: :class:`algorithms._peers.MOPSOCD` (pymoo 0.6.2's ``MOPSO_CD`` with
our seeded archive truncation, ``WholeIterations`` and ``FeasibleFront``) with the same random
draws, so a run equals the reference's for the same seed.

The reference's flow, which this module follows step by step:

* set-up: a sample and its velocities are drawn and the sample is *evaluated* (pymoo's
  ``_setup`` does so; the evaluations count against the budget), then all three are drawn again
  for the swarm that is actually used;
* after each evaluation the crowding archive is rebuilt (``_update_archive``): the first front
  of archive + old swarm + new swarm (dominance on F only, duplicates kept), cut to
  ``archive_size`` by tournaments of three on crowding distance;
* the front reported (``opt``) is that archive, feasible non-dominated members only;
* then pymoo's ``Algorithm.advance`` feeds the new swarm to the same archive once more
  (``Archive.add``): feasible first front (or least violation), exact duplicates of X removed,
  a random ``min(archive_size, 100)`` of it kept when it holds more than ``archive_size``;
* the leaders of the next move are drawn from that archive (binary tournaments on crowding
  distance), a personal best is replaced only by a position that dominates it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

from .._adapters import WholeIterations
from .ga import ArrayGA, ArraySurvival, _population, duplicates_within
from .operators import _clamp
from .pop import Pop


class _NoSurvival(ArraySurvival):
    """The swarm is replaced as a whole; the archive is kept apart."""


class MOPSOCD(WholeIterations, ArrayGA):
    """``MOPSOCD(pop_size, w, c1, c2, max_velocity_rate, archive_size)`` on arrays (pymoo's
    parameters and defaults). ``pop`` is the swarm, ``opt`` the feasible non-dominated members
    of the crowding archive."""

    def __init__(
        self,
        pop_size: int = 100,
        w: float = 0.6,
        c1: float = 2.0,
        c2: float = 2.0,
        max_velocity_rate: float = 0.5,
        archive_size: int = 200,
        **kwargs: Any,
    ) -> None:
        super().__init__(pop_size, _NoSurvival(), eliminate_duplicates=False, **kwargs)
        self.w = w
        self.c1 = c1
        self.c2 = c2
        self.max_velocity_rate = max_velocity_rate
        self.archive_size = archive_size
        self._cd = get_crowding_function("cd")
        self.v_max: np.ndarray | None = None
        self.velocities: np.ndarray | None = None
        self.pbest_x: np.ndarray | None = None
        self.pbest_f: np.ndarray | None = None
        #: the crowding archive (pymoo's ``self.archive``), rows of evaluated positions
        self.leaders: Pop | None = None
        #: what ``opt`` reports: the feasible non-dominated rows of the archive as rebuilt
        #: after the last evaluation (before ``Archive.add``)
        self.front: Pop | None = None
        self._front_objects: tuple[Pop, Population] | None = None

    @property
    def opt(self) -> Population | None:
        if self.front is None:
            return self.__dict__.get("_opt")
        if self._front_objects is None or self._front_objects[0] is not self.front:
            self._front_objects = (self.front, _population(self.front))
        return self._front_objects[1]

    @opt.setter
    def opt(self, value: Population | None) -> None:
        self.__dict__["_opt"] = value

    # --- set-up and first swarm ----------------------------------------------------------
    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        rng = self.random_state
        assert rng is not None
        xl, xu = problem.bounds()
        self.v_max = self.max_velocity_rate * (xu - xl)
        self.leaders = None
        # pymoo's ``_setup`` draws and evaluates a swarm that ``_initialize_infill`` replaces
        x = self._sample_swarm(rng)
        self.evaluator.eval_arrays(problem, x)

    def _sample_swarm(self, rng: np.random.Generator) -> np.ndarray:
        """A sample (pop_size, n_var) and its velocities, as pymoo draws them."""
        x = np.asarray(self.sampling._do(self.problem, self.pop_size, random_state=rng))
        self.velocities = rng.uniform(-self.v_max, self.v_max, (self.pop_size, self.problem.n_var))
        return x

    def _initial_x(self, rng: np.random.Generator) -> np.ndarray:
        return self._sample_swarm(rng)

    def _initialize_arrays(self, infills: Pop, rng: np.random.Generator) -> None:
        self._rebuild_archive(infills, rng)
        self.pbest_x = infills.X.copy()
        self.pbest_f = infills.F.copy()
        self._after_evaluation(infills, rng)

    # --- a move ------------------------------------------------------------------------
    def _offspring(self, rng: np.random.Generator) -> np.ndarray | None:
        """pymoo's ``_infill``: the swarm's new positions (pop_size, n_var)."""
        swarm = self.arrays
        assert swarm is not None and self.velocities is not None and self.pbest_x is not None
        lead = self._leaders_x(swarm, rng)
        n_var = self.problem.n_var
        # per particle r1 then r2: the same stream as pymoo's two draws per particle
        r = rng.random((self.pop_size, 2, n_var))
        x = swarm.X
        cognitive = self.c1 * r[:, 0] * (self.pbest_x - x)
        social = self.c2 * r[:, 1] * (lead - x)
        v = self.w * self.velocities + cognitive + social
        v = _clamp(v, -self.v_max, self.v_max)
        self.velocities = v
        xl, xu = self.problem.bounds()
        return _clamp(x + v, xl, xu)

    def _leaders_x(self, swarm: Pop, rng: np.random.Generator) -> np.ndarray:
        """pymoo's ``_select_diverse_leaders``: one leader's position per particle."""
        archive = self.leaders
        n = self.pop_size
        if archive is None or len(archive) == 0:
            return swarm.X[rng.integers(0, len(swarm), size=n)]
        if len(archive) == 1:
            return np.repeat(archive.X, n, axis=0)
        try:
            crowding = self._cd.do(archive.F)
        except Exception:
            return archive.X[self._leaders_in_turn(len(archive), rng)]
        # pymoo's scalar draws, idx1 then idx2 per particle, are this vector's (32-bit Lemire)
        idx = rng.integers(0, len(archive), size=(n, 2))
        first, second = idx[:, 0], idx[:, 1]
        pick = np.where(crowding[first] > crowding[second], first, second)
        return archive.X[pick]

    def _leaders_in_turn(self, n_archive: int, rng: np.random.Generator) -> np.ndarray:
        """pymoo's loop when the crowding distance raises: a random leader instead of the
        tournament's winner, drawn after the tournament's pair, (pop_size,) rows."""
        rows = []
        for _ in range(self.pop_size):
            first, second = int(rng.integers(0, n_archive)), int(rng.integers(0, n_archive))
            rows.append(first if first == second else int(rng.integers(0, n_archive)))
        return np.asarray(rows, dtype=np.intp)

    def _advance_arrays(self, infills: Pop | None, rng: np.random.Generator) -> None:
        swarm = self.arrays
        assert infills is not None and swarm is not None
        assert self.pbest_x is not None and self.pbest_f is not None
        self._rebuild_archive(Pop.merge(swarm, infills), rng)
        f, best = infills.F, self.pbest_f
        better = np.all(f <= best, axis=1) & np.any(f < best, axis=1)
        self.pbest_x[better] = infills.X[better]
        self.pbest_f[better] = f[better]
        self.arrays = infills
        self._after_evaluation(infills, rng)

    # --- the archive ---------------------------------------------------------------------
    def _rebuild_archive(self, pop: Pop, rng: np.random.Generator) -> None:
        """pymoo's ``_update_archive`` (with the seeded truncation of the reference)."""
        if len(pop) == 0:
            return
        archive = self.leaders
        combined = pop if archive is None or len(archive) == 0 else Pop.merge(archive, pop)
        rows = NonDominatedSorting().do(combined.F, only_non_dominated_front=True)
        nd = combined.take(rows)
        if len(nd) > self.archive_size:
            crowding = self._cd.do(nd.F)
            selected: list[int] = []
            remaining = list(range(len(nd)))
            while len(selected) < self.archive_size and remaining:
                size = min(3, len(remaining))
                tour = rng.choice(remaining, size=size, replace=False)
                best = int(tour[np.argmax(crowding[tour])])
                selected.append(best)
                remaining.remove(best)
            nd = nd.take(selected)
        self.leaders = nd

    def _after_evaluation(self, infills: Pop, rng: np.random.Generator) -> None:
        """The reported front, then pymoo's ``Archive.add(infills)``."""
        archive = self.leaders
        assert archive is not None
        feas = np.flatnonzero(archive.feasible)
        self.front = archive.take(feas[is_nondominated(archive.F[feas])] if len(feas) else feas)
        self.leaders = self._archive_add(archive, infills, rng)

    def _archive_add(self, archive: Pop, sols: Pop, rng: np.random.Generator) -> Pop:
        """pymoo's ``MultiObjectiveArchive.add`` with the seeded random truncation."""
        if len(archive) > 0:
            sols = Pop.merge(archive, sols)
        feas = np.flatnonzero(sols.feasible)
        if len(feas):
            sols = sols.take(feas)
            opt = sols.take(NonDominatedSorting().do(sols.F, only_non_dominated_front=True))
        else:
            opt = sols.take(np.flatnonzero(sols.CV == sols.CV[np.argmin(sols.CV)]))
        opt = opt.take(np.flatnonzero(~duplicates_within(opt.X, 1e-32)))
        max_size = self.archive_size
        if max_size and len(opt) > max_size:
            opt = opt.take(rng.choice(len(opt), size=min(max_size, 100), replace=False))
        return opt
