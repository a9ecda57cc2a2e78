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

import dataclasses
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.problem import Problem
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function
from scipy.spatial.distance import cdist

from .._adapters import WholeIterations
from .ga import ArrayGA, ArraySurvival, _candidates
from .operators import _clamp
from .pop import Pop


class _NoSurvival(ArraySurvival):
    """The swarm is replaced as a whole; the archive is kept apart."""


def archive_rows(merged: Pop) -> np.ndarray:
    """Rows pymoo's ``MultiObjectiveArchive.add`` keeps of the merged archive and newcomers,
    before any truncation: the feasible first front (duplicates in F kept), else every row of
    the least violation; then exact duplicates of X (ε = 1e-32) removed, the first kept."""
    feas = np.flatnonzero(merged.feasible)
    if len(feas):
        rows = feas[is_nondominated(merged.F[feas].astype(float), keep_weakly=True)]
    else:
        cv = merged.CV
        rows = np.flatnonzero(cv == cv[np.argmin(cv)])
    return rows[~repeats(merged.X[rows], 1e-32)]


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
        self.v_max: np.ndarray = np.empty(0)  # set with the problem
        self.velocities: np.ndarray | None = None
        self.pbest_x: np.ndarray | None = None
        self.pbest_f: np.ndarray | None = None
        #: pymoo's ``self.archive`` after ``Archive.add``: where leaders are drawn from
        self.leaders: Pop | None = None
        #: the archive as ``_update_archive`` left it, whose feasible front ``opt`` reports
        self.crowded: Pop | None = None

    def _reported_source(self) -> Pop | None:
        return self.crowded

    def _reported(self, source: Pop) -> Pop:
        """The feasible non-dominated members of the crowded archive."""
        feas = np.flatnonzero(source.feasible)
        return source.take(feas[is_nondominated(source.F[feas])] if len(feas) else feas)

    # --- set-up and first swarm ----------------------------------------------------------
    def _setup(self, problem: Problem, **kwargs: Any) -> None:
        rng = self.random_state
        assert rng is not None
        xl, xu = problem.bounds()
        self.v_max = self.max_velocity_rate * (xu - xl)
        self.leaders = self.crowded = None
        # pymoo's ``_setup`` draws and evaluates a swarm that ``_initialize_infill`` replaces
        self.evaluator.eval_arrays(problem, self._sample_swarm(rng))

    def _sample_swarm(self, rng: np.random.Generator) -> np.ndarray:
        """A sample (pop_size, n_var) and its velocities, as pymoo draws them."""
        x = np.asarray(self.sampling._do(self.problem, self.pop_size, random_state=rng))
        self.velocities = rng.uniform(-self.v_max, self.v_max, (self.pop_size, self.problem.n_var))
        return x

    def _initial_x(self, rng: np.random.Generator) -> np.ndarray:
        return self._sample_swarm(rng)

    def _initialize_arrays(self, infills: Pop, rng: np.random.Generator) -> None:
        self._rebuild_archive([infills], rng)
        self.pbest_x = infills.X.copy()
        self.pbest_f = infills.F.copy()
        self._archive_add(infills, rng)

    # --- a move ------------------------------------------------------------------------
    def _offspring(self, rng: np.random.Generator) -> np.ndarray | None:
        """pymoo's ``_infill``: the swarm's new positions (pop_size, n_var)."""
        swarm = self.arrays
        assert swarm is not None and self.velocities is not None and self.pbest_x is not None
        lead = self._leaders_x(swarm, rng)
        # per particle r1 then r2: the same stream as pymoo's two draws per particle
        r = rng.random((self.pop_size, 2, self.problem.n_var))
        x = swarm.X
        cognitive = self.c1 * r[:, 0] * (self.pbest_x - x)
        social = self.c2 * r[:, 1] * (lead - x)
        v = _clamp(self.w * self.velocities + cognitive + social, -self.v_max, self.v_max)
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
        return archive.X[np.where(crowding[first] > crowding[second], first, second)]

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
        self._rebuild_archive([swarm, infills], rng)
        # the crowding distance of two points is infinite for both: only dominance replaces
        f, best = infills.F, self.pbest_f
        better = np.all(f <= best, axis=1) & np.any(f < best, axis=1)
        self.pbest_x[better] = infills.X[better]
        self.pbest_f[better] = f[better]
        self.arrays = infills
        self._archive_add(infills, rng)

    # --- the archive ---------------------------------------------------------------------
    def _rebuild_archive(self, parts: list[Pop], rng: np.random.Generator) -> None:
        """pymoo's ``_update_archive`` of the swarm(s) ``parts`` (with the seeded
        truncation of the reference): sets :attr:`crowded`."""
        if self.leaders is not None and len(self.leaders):
            parts = [self.leaders, *parts]
        combined = _concat(parts)
        if len(combined) == 0:
            return
        # pymoo's rank 0: every non-dominated row, duplicates included, in order
        rows = np.flatnonzero(is_nondominated(combined.F.astype(float), keep_weakly=True))
        if len(rows) > self.archive_size:
            crowding = self._cd.do(combined.F[rows])
            rows = rows[crowding_tournaments(crowding, self.archive_size, rng)]
        self.leaders = self.crowded = combined.take(rows)

    def _archive_add(self, sols: Pop, rng: np.random.Generator) -> None:
        """pymoo's ``MultiObjectiveArchive.add(sols)`` on :attr:`leaders`, with the seeded
        random truncation: the feasible first front, exact duplicates of X removed."""
        archive = self.leaders
        merged = sols if archive is None or len(archive) == 0 else _concat([archive, sols])
        rows = archive_rows(merged)
        max_size = self.archive_size
        if max_size and len(rows) > max_size:
            rows = rows[rng.choice(len(rows), size=min(max_size, 100), replace=False)]
        self.leaders = merged.take(rows)


def _concat(parts: list[Pop]) -> Pop:
    """The rows of ``parts`` in order, without their ``data`` (archives keep none)."""
    return Pop.merge(*(dataclasses.replace(p, data={}) for p in parts))


def repeats(x: np.ndarray, epsilon: float) -> np.ndarray:
    """(n,) bool: row i lies within ``epsilon`` of an earlier row (pymoo's
    ``DefaultDuplicateElimination`` against itself), as ``ga.duplicates_within`` but masking
    the pairs with a triangular mask rather than index arrays."""
    dup = np.zeros(len(x), dtype=bool)
    rows = _candidates(x, x, epsilon, itself=True)
    if len(rows) > 1:
        sub = x[rows].astype(float)
        close = cdist(sub, sub) <= epsilon  # NaN distances compare False, as pymoo's inf
        dup[rows] = np.tril(close, -1).any(axis=1)
    return dup


_WORD = np.uint64(32)
_LOW = np.uint64(0xFFFFFFFF)


def crowding_tournaments(
    crowding: np.ndarray, n_select: int, rng: np.random.Generator
) -> list[int]:
    """pymoo's truncation by tournaments of three on crowding distance (``_update_archive``,
    ``CrowdingDistanceTournamentSurvival``): ``n_select`` rows out of ``len(crowding)``, each
    the first of the highest crowding among three distinct rows drawn from those not yet
    selected, in the order selected.

    Each tournament is ``rng.choice(remaining, 3, replace=False)``, which numpy makes by
    Floyd's method (bounded draws in [0, m − 3], [0, m − 2], [0, m − 1], a repeat replaced by
    the bound) and then shuffles (draws in [0, 2] and [0, 1]): five 32-bit Lemire draws. They
    are made here for all tournaments at once as raw 32-bit words (the same words numpy's
    bounded draws consume) and turned into positions with Lemire's multiplication. Lemire
    rejects a word with probability below m / 2³²; should one be rejected the generator is
    rewound and the tournaments are drawn one by one as pymoo does. The tournaments among
    fewer than four rows (at most the last three) are drawn one by one too.
    """
    n = len(crowding)
    k = min(n_select, n)
    if k <= 0:
        return []
    cd = crowding.tolist()
    if np.isnan(crowding).any():
        # np.argmax ranks NaN first; the loop below compares with >
        return _tournaments_in_turn(crowding, list(range(n)), k, rng)
    n_fast = max(0, min(k, n - 3))
    remaining = list(range(n))
    selected: list[int] = []
    if n_fast:
        state = rng.bit_generator.state
        m = np.arange(n, n - n_fast, -1, dtype=np.uint64)
        bound = np.stack([m - 2, m - 1, m, np.full_like(m, 3), np.full_like(m, 2)], axis=1)
        product = rng.integers(0, 1 << 32, size=(n_fast, 5), dtype=np.uint64) * bound
        threshold = (np.uint64(1 << 32) - bound) % bound
        if np.any((product & _LOW) < threshold):
            rng.bit_generator.state = state
            return _tournaments_in_turn(crowding, remaining, k, rng)
        v = (product >> _WORD).astype(np.intp)
        first = v[:, 0]
        top = n - 1 - np.arange(n_fast)  # m − 1, the bound that replaces a repeat
        second = np.where(v[:, 1] == first, top - 1, v[:, 1])
        third = np.where((v[:, 2] == first) | (v[:, 2] == second), top, v[:, 2])
        tour = np.stack([first, second, third], axis=1)
        rows = np.arange(n_fast)
        for i, j in ((2, v[:, 3]), (1, v[:, 4])):
            moved = tour[rows, j]
            tour[rows, j] = tour[:, i]
            tour[:, i] = moved
        for p, q, r in tour.tolist():
            a, b, c = remaining[p], remaining[q], remaining[r]
            best = a
            if cd[b] > cd[best]:
                best = b
            if cd[c] > cd[best]:
                best = c
            selected.append(best)
            remaining.remove(best)
    return selected + _tournaments_in_turn(crowding, remaining, k - n_fast, rng)


def _tournaments_in_turn(
    crowding: np.ndarray, remaining: list[int], k: int, rng: np.random.Generator
) -> list[int]:
    """pymoo's loop: ``k`` tournaments among ``remaining`` (which it consumes)."""
    selected: list[int] = []
    while len(selected) < k and remaining:
        size = min(3, len(remaining))
        tour = rng.choice(remaining, size=size, replace=False)
        best = int(tour[np.argmax(crowding[tour])])
        selected.append(best)
        remaining.remove(best)
    return selected
