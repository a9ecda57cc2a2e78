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
* the swarm is SPEA2's environmental selection (``SPEA2Survival``, raw distances) of the old
  and the new particles; ``opt`` its feasible non-dominated members.

SPEA2's truncation removes one point at a time, the one whose sorted distances to the others
are lexicographically smallest; pymoo sorts the whole distance matrix for every removal. Here
only the rows that tie on the nearest distance are sorted (the others cannot be smallest), and
the nearest distances are updated after each removal: the same point is removed each time.
"""

from __future__ import annotations

import heapq
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.problem import Problem
from pymoo.operators.mutation.pm import PolynomialMutation
from pymoo.operators.survival.rank_and_crowding.metrics import get_crowding_function

from .._adapters import WholeIterations
from .ga import ArrayGA, ArraySurvival, mutation_arrays
from .mopso_cd import _concat, crowding_tournaments, repeats
from .operators import _clamp
from .pop import Pop


class CrowdingTournamentSurvival(ArraySurvival):
    """pymoo's ``CrowdingDistanceTournamentSurvival`` (tournaments of three) on arrays."""

    def __init__(self) -> None:
        self._cd = get_crowding_function("cd")

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        return pop.take(crowding_tournaments(self._cd.do(pop.F), n_survive, rng))


class SPEA2Survival(ArraySurvival):
    """pymoo's ``SPEA2Survival(normalize=False)`` on arrays."""

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        return pop.take(spea2_rows(pop.F.astype(float), n_survive))


def spea2_rows(f: np.ndarray, n_survive: int) -> np.ndarray:
    """The rows of ``f`` (n, m) SPEA2 keeps, in pymoo's order (n_survive,)."""
    n = len(f)
    # pymoo's ``Dominator.calc_domination_matrix`` (epsilon 0.0) as broadcast comparisons
    smaller = np.any(f[:, None, :] + 0.0 < f[None, :, :], axis=2)
    larger = np.any(f[:, None, :] > f[None, :, :] + 0.0, axis=2)
    dominates = smaller & ~larger
    dominated = larger & ~smaller
    strength = dominates.sum(axis=1)
    raw = (dominated * strength).sum(axis=1)
    k = int(np.sqrt(n))
    if k >= n:
        k = n - 1
    # ``vectorized_cdist``: the squares summed over the objectives of (n·n, m) rows
    # (f_i − f_j)² laid out as pymoo's (n·n, m) rows, summed in the same order
    dists = np.sqrt(((f[:, None, :] - f[None, :, :]) ** 2).sum(axis=2))
    np.fill_diagonal(dists, np.inf)
    density = 1 / (np.sort(dists, axis=1)[:, k] + 2)
    fitness = raw + density
    survivors = np.flatnonzero(~np.any(dominated, axis=1))
    if len(survivors) < n_survive:
        rest = np.flatnonzero(np.any(dominated, axis=1))
        rest = rest[fitness[rest].argsort()]
        return np.concatenate([survivors, rest[: n_survive - len(survivors)]])
    if len(survivors) > n_survive:
        return survivors[_truncate(dists[np.ix_(survivors, survivors)], n_survive)]
    return survivors


def _truncate(sub: np.ndarray, n_survive: int) -> np.ndarray:
    """SPEA2's truncation of the points whose distances are ``sub`` (s, s), diagonal inf:
    the positions kept, ascending.

    Each row is sorted once; a heap holds every live point's nearest live distance (stale
    entries are renewed when they surface, nearest distances only grow). The points tied at
    the smallest are compared on their sorted live distances, the first of equal rows wins,
    which is the removal pymoo's ``lexsort`` of the sorted matrix makes."""
    s = len(sub)
    if np.isnan(sub).any():
        return _truncate_as_pymoo(sub, n_survive)
    order = np.argsort(sub, axis=1, kind="stable")
    cols: list[list[int]] = order.tolist()
    vals: list[list[float]] = np.take_along_axis(sub, order, axis=1).tolist()
    alive = [True] * s
    ptr = [0] * s

    def nearest(i: int) -> float:
        row, p = cols[i], ptr[i]
        while not alive[row[p]]:
            p += 1
        ptr[i] = p
        return vals[i][p]

    def before(i: int, j: int) -> bool:
        """Point i's sorted live distances are lexicographically below point j's."""
        ci, cj, vi, vj = cols[i], cols[j], vals[i], vals[j]
        p, q = ptr[i], ptr[j]
        while p < s:
            while p < s and not alive[ci[p]]:
                p += 1
            while q < s and not alive[cj[q]]:
                q += 1
            if p >= s:
                return False
            if vi[p] != vj[q]:
                return vi[p] < vj[q]
            p += 1
            q += 1
        return False

    heap = [(vals[i][0], i) for i in range(s)]
    heapq.heapify(heap)
    for _ in range(s - n_survive):
        tied: list[int] = []
        least = np.inf
        while True:
            value, i = heapq.heappop(heap)
            now = nearest(i)
            if now != value:
                heapq.heappush(heap, (now, i))
                continue
            if tied and value != least:
                heapq.heappush(heap, (value, i))
                break
            least = value
            tied.append(i)
            if not heap:
                break
        tied.sort()
        out = tied[0]
        for j in tied[1:]:
            if before(j, out):
                out = j
        alive[out] = False
        for j in tied:
            if j != out:
                heapq.heappush(heap, (least, j))
    return np.flatnonzero(alive)


def _truncate_as_pymoo(sub: np.ndarray, n_survive: int) -> np.ndarray:
    """pymoo's loop: the whole sorted matrix of the survivors per removal."""
    keep = list(range(len(sub)))
    while len(keep) > n_survive:
        d = sub[np.ix_(keep, keep)]
        i = np.lexsort(np.sort(d, axis=1).T[::-1])[0]
        keep = [keep[j] for j in range(len(keep)) if j != i]
    return np.asarray(keep, dtype=np.intp)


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
            SPEA2Survival(),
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
        sols = Pop(sols.X, sols.F, sols.G, sols.CV)
        merged = sols if archive is None or len(archive) == 0 else _concat([archive, sols])
        feas = np.flatnonzero(merged.feasible)
        if len(feas):
            rows = feas[is_nondominated(merged.F[feas].astype(float), keep_weakly=True)]
        else:
            cv = merged.CV
            rows = np.flatnonzero(cv == cv[np.argmin(cv)])
        opt = merged.take(rows[~repeats(merged.X[rows], 1e-32)])
        if self.pop_size and len(opt) > self.pop_size:
            k = min(self.pop_size, self.elite_size)
            opt = self.truncation.do(self.problem, opt, k, rng, self)
        self.elites = opt
