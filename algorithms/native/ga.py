"""pymoo's genetic-algorithm flow on arrays: sampling, mating (selection, crossover, mutation,
duplicate elimination), one ``evaluate`` call per generation and survival.

Each step mirrors its pymoo counterpart (``Initialization``, ``InfillCriterion.do`` with
``Mating``, ``Crossover.do``, ``Mutation.do``, ``DefaultDuplicateElimination``,
``Survival.do``, ``GeneticAlgorithm``) and calls the same array kernels (pymoo's crossover and
mutation ``_do``, its non-dominated sorting, crowding and ``randomized_argsort``) with the same
generator in the same order, so a run equals pymoo's own for the same seed. What is left out
is pymoo's object model: no ``Individual`` is built until someone reads ``pop`` or ``opt``.

An algorithm subclasses :class:`ArrayGA` and supplies a survival (:class:`ArraySurvival`), a
parent selection (:meth:`ArrayGA._select`) and, if its pymoo class reports something other
than the feasible non-dominated members of the population, :meth:`ArrayGA._optimum_rows`.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
from moocore import is_nondominated
from pymoo.core.algorithm import Algorithm
from pymoo.core.crossover import Crossover
from pymoo.core.mutation import Mutation
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.sampling import Sampling
from pymoo.core.variable import get
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
from scipy.spatial.distance import cdist

from .evaluator import ArrayEvaluator
from .operators import PM_CLASSES, SBX_CLASSES, pm, sbx
from .pop import Pop, split_by_feasibility


class ArraySurvival:
    """pymoo's ``Survival.do`` on a :class:`Pop`: with ``filter_infeasible`` (and a
    constrained problem) the feasible rows go through :meth:`_do` and the infeasible ones
    fill the remaining places in order of violation."""

    filter_infeasible: bool = True

    def do(
        self,
        problem: Problem,
        pop: Pop,
        n_survive: int | None,
        rng: np.random.Generator,
        algorithm: Any = None,
    ) -> Pop:
        """The survivors of ``pop`` (at most ``n_survive`` rows, in pymoo's order)."""
        if len(pop) == 0:
            return pop
        n = len(pop) if n_survive is None else min(n_survive, len(pop))
        if not (self.filter_infeasible and problem.has_constraints()):
            return self._do(problem, pop, n, rng, algorithm)
        feas, infeas = split_by_feasibility(pop)
        if len(feas) == 0:
            survivors = pop.take(feas)
        else:
            survivors = self._do(problem, pop.take(feas), min(len(feas), n), rng, algorithm)
        missing = n - len(survivors)
        if missing > 0:
            survivors = Pop.merge(survivors, pop.take(infeas[:missing]))
        return survivors

    def _do(
        self, problem: Problem, pop: Pop, n_survive: int, rng: np.random.Generator, algorithm: Any
    ) -> Pop:
        raise NotImplementedError


def crossover_arrays(
    crossover: Crossover, problem: Problem, parents_x: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """pymoo's ``Crossover.do`` on the parents' positions ``parents_x`` (n_parents, n_matings,
    n_var): returns the offspring (n_offsprings · n_matings, n_var)."""
    n_parents, n_offsprings = crossover.n_parents, crossover.n_offsprings
    x = parents_x if crossover.vtype is None else parents_x.astype(crossover.vtype)
    _, n_matings, n_var = x.shape
    out = np.empty((n_offsprings, n_matings, n_var), dtype=x.dtype)
    prob = get(crossover.prob, size=n_matings)
    cross = rng.random(n_matings) < prob
    if np.any(cross):
        if type(crossover) in SBX_CLASSES:
            q = sbx(crossover, problem, x, rng)
        else:
            q = crossover._do(problem, x, random_state=rng)
        out[:, cross] = q[:, cross]
    for k in np.flatnonzero(~cross):
        if n_offsprings < n_parents:
            s: Any = rng.choice(np.arange(n_parents), size=n_offsprings, replace=False)
        elif n_offsprings == n_parents:
            s = np.arange(n_parents)
        else:
            s = []
            while len(s) < n_offsprings:
                s.extend(rng.permutation(n_parents))
            s = s[:n_offsprings]
        out[:, k] = np.copy(x[s, k])
    return out.reshape(-1, n_var)


def mutation_arrays(
    mutation: Mutation, problem: Problem, x: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """pymoo's ``Mutation.do`` on positions ``x`` (n, n_var): the mutated copy (n, n_var)."""
    if type(mutation) in PM_CLASSES:
        mutated = pm(mutation, problem, x, rng)
    else:
        mutated = mutation._do(problem, x, random_state=rng)
    prob = get(mutation.prob, size=len(x))
    hit = rng.random(size=len(x)) <= prob
    out = np.array(x, dtype=float if x.dtype == object else x.dtype)
    out[hit] = mutated[hit]
    return out


def duplicates_within(x: np.ndarray, epsilon: float, col: int | None = None) -> np.ndarray:
    """(n,) bool: row i lies within ``epsilon`` of an earlier row (pymoo's default
    duplicate elimination against itself: scipy's ``cdist``, NaN distances never close).
    ``col``: the coordinate that preselects candidates (:func:`_candidates`)."""
    dup = np.zeros(len(x), dtype=bool)
    rows = _candidates(x, x, epsilon, itself=True, col=col)
    if len(rows) > 1:
        sub = x[rows].astype(float)
        d = cdist(sub, sub)
        # pymoo masks the upper triangle with the diagonal: only earlier rows count
        d = np.where(np.tri(len(sub), len(sub), -1, dtype=bool), d, np.inf)
        d[np.isnan(d)] = np.inf
        dup[rows] = np.any(d <= epsilon, axis=1)
    return dup


def duplicates_of(
    x: np.ndarray, other: np.ndarray, epsilon: float, col: int | None = None
) -> np.ndarray:
    """(n,) bool: row i of ``x`` lies within ``epsilon`` of a row of ``other``."""
    dup = np.zeros(len(x), dtype=bool)
    rows = _candidates(x, other, epsilon, itself=False, col=col)
    if len(rows):
        d = cdist(x[rows].astype(float), other.astype(float))
        d[np.isnan(d)] = np.inf
        dup[rows] = np.any(d <= epsilon, axis=1)
    return dup


def _candidates(
    x: np.ndarray, other: np.ndarray, epsilon: float, *, itself: bool, col: int | None = None
) -> np.ndarray:
    """Rows of ``x`` that have a row of ``other`` (another row, when ``other`` is ``x``) within
    a little more than ``epsilon`` in coordinate ``col`` (default: the one ``other`` spreads
    most): only they can lie within ``epsilon`` in distance, so pymoo's all-pairs ``cdist``
    is computed for them alone (the same per-pair values, a fraction of the pairs). Any
    coordinate is correct; a spread one keeps the candidates few. The slack covers the
    rounding of the squared terms."""
    if len(x) == 0 or len(other) == 0:
        return np.empty(0, dtype=np.intp)
    if col is None:
        col = int(np.argmax(np.ptp(other, axis=0))) if len(other) > 1 else 0
    ref = np.sort(other[:, col].astype(float))
    v = x[:, col].astype(float)
    tol = 16.0 * epsilon + 1e-300
    hits = np.searchsorted(ref, v + tol, side="right") - np.searchsorted(ref, v - tol, side="left")
    return np.flatnonzero(hits > (1 if itself else 0))


def eliminate_duplicates(
    x: np.ndarray, *others: np.ndarray, epsilon: float = 1e-16, col: int | None = None
) -> np.ndarray:
    """The rows of ``x`` that duplicate neither an earlier row nor a row of ``others``, in
    order (pymoo's ``DefaultDuplicateElimination.do(x, *others)``)."""
    if len(x) == 0:
        return x
    x = x[~duplicates_within(x, epsilon, col)]
    for other in others:
        if len(other) > 0:
            if len(x) == 0:
                break
            x = x[~duplicates_of(x, other, epsilon, col)]
    return x


class ArrayGA(Algorithm):
    """A pymoo ``GeneticAlgorithm`` whose population is a :class:`Pop`.

    Parameters are pymoo's: ``pop_size``, ``sampling``, ``crossover``, ``mutation``,
    ``survival`` (an :class:`ArraySurvival`), ``n_offsprings`` (default ``pop_size``),
    ``eliminate_duplicates`` (pymoo's default elimination, ε = 1e-16, or none),
    ``advance_after_initial_infill`` (survival on the first population), and whatever pymoo's
    ``Algorithm`` takes. A generation never evaluates past an ``("n_eval", B)`` budget: the
    last one produces only the offspring that are left (as :class:`~algorithms._adapters.BudgetedGA`
    does for pymoo's classes).
    """

    #: which implementation produced a run (recorded with it)
    implementation: ClassVar[str] = "native"

    def __init__(
        self,
        pop_size: int,
        survival: ArraySurvival,
        *,
        sampling: Sampling | None = None,
        crossover: Crossover | None = None,
        mutation: Mutation | None = None,
        n_offsprings: int | None = None,
        eliminate_duplicates: bool = True,
        advance_after_initial_infill: bool = False,
        n_max_iterations: int = 100,
        **kwargs: Any,
    ) -> None:
        super().__init__(evaluator=ArrayEvaluator(), **kwargs)
        self.pop_size = pop_size
        self.survival = survival
        self.sampling = sampling if sampling is not None else FloatRandomSampling()
        self.crossover = crossover if crossover is not None else SBX(eta=15, prob=0.9)
        self.mutation = mutation if mutation is not None else PM(eta=20)
        self.n_offsprings = pop_size if n_offsprings is None else n_offsprings
        self.eliminate_duplicates = eliminate_duplicates
        self.advance_after_initial_infill = advance_after_initial_infill
        self.n_max_iterations = n_max_iterations
        self.arrays: Pop | None = None
        self._objects: tuple[Pop, Population] | None = None
        self._front: tuple[Pop, Population] | None = None

    # --- pymoo's attributes, built from the arrays when read --------------------------------
    @property
    def pop(self) -> Population | None:
        if self.arrays is None:
            return self.__dict__.get("_pop")
        if self._objects is None or self._objects[0] is not self.arrays:
            self._objects = (self.arrays, _population(self.arrays))
        return self._objects[1]

    @pop.setter
    def pop(self, value: Population | None) -> None:
        if self.__dict__.get("arrays") is not None and value is not None:
            # a population given from outside during a run replaces the arrays (its
            # per-individual data, such as rank, is recomputed by the next survival)
            if self._objects is None or value is not self._objects[1]:
                self.arrays = from_population(value)
            return
        self.__dict__["_pop"] = value

    @property
    def opt(self) -> Population | None:
        source = self._reported_source()
        if source is None:
            return self.__dict__.get("_opt")
        if self._front is None or self._front[0] is not source:
            self._front = (source, _population(self._reported(source)))
        return self._front[1]

    @opt.setter
    def opt(self, value: Population | None) -> None:
        # derived from the state during a run: a value set then would be silently ignored, so
        # it is refused (pymoo itself sets opt only before the first generation)
        if self.__dict__.get("arrays") is not None:
            raise AttributeError(
                f"{type(self).__name__}.opt is derived from its population during a run; "
                "assign pop instead"
            )
        self.__dict__["_opt"] = value

    def _set_optimum(self) -> None:
        """Nothing to do: ``opt`` is derived from the arrays when it is read."""

    def ask(self) -> Any:
        raise NotImplementedError(_NO_ASK_TELL.format(type(self).__name__))

    def tell(self, *args: Any, **kwargs: Any) -> Any:
        raise NotImplementedError(_NO_ASK_TELL.format(type(self).__name__))

    def infill(self) -> Any:
        raise NotImplementedError(_NO_ASK_TELL.format(type(self).__name__))

    def advance(self, *args: Any, **kwargs: Any) -> Any:
        raise NotImplementedError(_NO_ASK_TELL.format(type(self).__name__))

    def _reported_source(self) -> Pop | None:
        """The state ``opt`` is derived from, None before the run; ``opt`` is rebuilt when it
        is replaced (its identity is the cache key): the population, for most algorithms."""
        return self.arrays

    def _reported(self, source: Pop) -> Pop:
        """What ``opt`` reports of ``source``: its rows :meth:`_optimum_rows`."""
        return source.take(self._optimum_rows())

    def _optimum_rows(self) -> np.ndarray:
        """Rows of the population reported as ``opt``: the feasible non-dominated ones in the
        order of pymoo's ``filter_optimum`` followed by our ``FeasibleFront`` (which keeps the
        first of exact duplicates)."""
        pop = self.arrays
        assert pop is not None
        feas = np.flatnonzero(pop.feasible)
        if len(feas) == 0:
            return feas
        f = pop.F[feas]
        if f.shape[1] > 1:
            rows = feas[NonDominatedSorting().do(f, only_non_dominated_front=True)]
        else:
            rows = feas[[int(np.argmin(f[:, 0]))]]
        return rows[is_nondominated(pop.F[rows])]

    # --- the flow --------------------------------------------------------------------------
    def _remaining_budget(self) -> int | None:
        if isinstance(self.termination, MaximumFunctionCallTermination):
            return int(self.termination.n_max_evals - self.evaluator.n_eval)
        return None

    def _evaluate(self, x: np.ndarray) -> Pop:
        f, g, h, cv = self.evaluator.eval_all(self.problem, x)
        return Pop(x, f, g, cv, H=h)

    def next(self) -> None:
        """One generation: the first evaluates the initial sample, every later one mates,
        evaluates the offspring in one call and selects the survivors."""
        rng = self.random_state
        assert rng is not None
        if not getattr(self, "is_initialized", False):
            self._initialize()
            infills = self._evaluate(self._initial_x(rng))
            self.n_iter = 1
            self.arrays = infills
            self._initialize_arrays(infills, rng)
            self.is_initialized = True
        else:
            x = self._offspring(rng)
            if x is None:
                self.termination.force_termination = True
                self._advance_arrays(None, rng)
            else:
                self._advance_arrays(self._evaluate(x), rng)
        self._post_advance()
        if self.termination.has_terminated():
            self.finalize()

    def _initial_x(self, rng: np.random.Generator) -> np.ndarray:
        """pymoo's ``Initialization.do``: a sample of ``pop_size``, duplicates removed."""
        if isinstance(self.sampling, np.ndarray):
            x = np.atleast_2d(self.sampling)
        else:
            x = np.asarray(self.sampling._do(self.problem, self.pop_size, random_state=rng))
        if self.eliminate_duplicates:
            x = eliminate_duplicates(x, col=self._spread_column())
        return x

    def _initialize_arrays(self, infills: Pop, rng: np.random.Generator) -> None:
        if self.advance_after_initial_infill:
            self.arrays = self.survival.do(self.problem, infills, len(infills), rng, self)

    def _advance_arrays(self, infills: Pop | None, rng: np.random.Generator) -> None:
        assert self.arrays is not None
        pop = self.arrays if infills is None else Pop.merge(self.arrays, infills)
        self.arrays = self.survival.do(self.problem, pop, self.pop_size, rng, self)

    def _offspring(self, rng: np.random.Generator) -> np.ndarray | None:
        """pymoo's ``_infill`` with the budget rule: (k, n_var) new positions, or None when
        mating produced none."""
        n = self.n_offsprings
        left = self._remaining_budget()
        if left is not None and 0 < left < n:
            n = left
        x = self._mate(n, rng)
        return None if len(x) == 0 else x

    def _mate(self, n_offsprings: int, rng: np.random.Generator) -> np.ndarray:
        """pymoo's ``InfillCriterion.do`` with ``Mating``: repeat selection, crossover and
        mutation until ``n_offsprings`` positions that duplicate neither the population nor
        each other are found (at most ``n_max_iterations`` rounds)."""
        pop = self.arrays
        assert pop is not None
        n_var = self.problem.n_var
        off = np.empty((0, n_var))
        rounds = 0
        while len(off) < n_offsprings:
            missing = n_offsprings - len(off)
            n_matings = math.ceil(missing / self.crossover.n_offsprings)
            parents = self._select(pop, n_matings, self.crossover.n_parents, rng)
            x = crossover_arrays(self.crossover, self.problem, pop.X[parents.T], rng)
            x = mutation_arrays(self.mutation, self.problem, x, rng)
            if self.eliminate_duplicates:
                x = eliminate_duplicates(x, pop.X, off, col=self._spread_column())
            if len(off) + len(x) > n_offsprings:
                x = x[:missing]
            off = np.concatenate([off, x]) if len(off) else x
            rounds += 1
            if rounds >= self.n_max_iterations:
                break
        return off

    def _spread_column(self) -> int:
        """The variable with the widest bounds: where positions differ most, so that the
        duplicate test's preselection by one coordinate keeps few candidates."""
        return int(np.argmax(np.asarray(self.problem.xu) - np.asarray(self.problem.xl)))

    def _select(
        self, pop: Pop, n_select: int, n_parents: int, rng: np.random.Generator
    ) -> np.ndarray:
        """Parents' rows (n_select, n_parents)."""
        raise NotImplementedError


def coins(rng: np.random.Generator, k: int) -> np.ndarray:
    """(k,) ints in {0, 1}: what ``k`` successive ``rng.choice([a, b])`` calls pick (0 → a),
    the way pymoo breaks a tie, drawn in one call. ``choice`` of two draws one bounded
    integer, and numpy's bounded integers below 2³² take one 32-bit output each whether asked
    one at a time or together (tested, also with a half-word left in the generator)."""
    return rng.integers(0, 2, size=k)


def tournament_pairs(
    n_select: int, n_parents: int, n_pop: int, rng: np.random.Generator
) -> np.ndarray:
    """pymoo's ``TournamentSelection`` draw for pressure 2: (n_select · n_parents, 2) rows,
    from as many random permutations of the population as needed."""
    n_random = n_select * n_parents * 2
    n_perms = math.ceil(n_random / n_pop)
    perms = np.concatenate([rng.permutation(n_pop) for _ in range(n_perms)])[:n_random]
    return np.reshape(perms, (n_select * n_parents, 2))


_NO_ASK_TELL = (
    "{} runs on arrays under minimize() or next(), not pymoo's ask/tell (infill/advance) "
    "interface; for ask/tell use the pymoo flow it reproduces: "
    "algorithms.create_reference(name, ...)"
)


def from_population(objects: Population) -> Pop:
    """A :class:`Pop` of an evaluated pymoo Population (X, F, G, H and pymoo's CV)."""
    x, f, cv = objects.get("X", "F", "CV")
    n = len(objects)
    g = objects.get("G")
    g = np.zeros((n, 0)) if g is None or np.size(g) == 0 else np.asarray(g, dtype=float)
    h = objects.get("H")
    h = None if h is None or np.size(h) == 0 else np.asarray(h, dtype=float).reshape(n, -1)
    return Pop(
        np.asarray(x, dtype=float),
        np.asarray(f, dtype=float).reshape(n, -1),
        g.reshape(n, -1),
        np.asarray(cv, dtype=float).reshape(-1),
        H=h,
    )


def _population(pop: Pop) -> Population:
    """pymoo Individuals for ``pop``'s rows, with the per-individual ``data`` attributes."""
    # H too, so that pymoo's Individuals compute the violation (and feasibility) we used
    parts = {"X": pop.X, "F": pop.F, "G": pop.G}
    if pop.H is not None:
        parts["H"] = pop.H
    objects = Population.new(**parts)
    for name, values in pop.data.items():
        objects.set(name, values)
    return objects
