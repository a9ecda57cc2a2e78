"""Contract checks for optimiser factories, for a plug-in's own tests (and for ours).

Every check is a plain function that returns ``None`` when the factory meets the contract and
raises ``AssertionError`` otherwise, with a message that names the factory, the problem and
what failed. Nothing here imports pytest, so the checks run under any test runner::

    # in a plug-in's tests/test_contract.py
    from algorithms.testing import check_algorithm, check_reproducible_in_fresh_process
    from my_plugin import make_optimiser  # make_optimiser(pop_size=100, ...) -> Algorithm

    def test_contract():
        check_algorithm(make_optimiser)

    def test_same_seed_same_result_in_a_fresh_process():
        check_reproducible_in_fresh_process("my_plugin:make_optimiser")

A *factory* is a callable taking ``pop_size`` as a keyword and returning a fresh pymoo
``Algorithm`` (a registry entry's factory, or ``functools.partial(algorithms.create, name)``).
The contract, checked on pymoo's ``zdt1``, ``tnk`` (constrained) and ``dtlz2`` (3 objectives)
under ``pymoo.optimize.minimize(problem, algorithm, ("n_eval", budget), seed=seed)``:

* every evaluated decision vector lies within ``[xl, xu]`` (slack 1e-12 × max(1, |bound|));
* at most ``budget`` and at least ``budget - pop_size`` evaluations;
* the reported front (``res.X``, ``res.F``, ``res.G``) is non-dominated (no duplicates
  either), feasible (``G <= 0``) on constrained problems, and made of evaluated points with
  the objective values they were evaluated to (an empty front is accepted on constrained
  problems only);
* the same seed gives a bit-identical result (front and last population) on every problem,
  another seed a different one;
* the fresh algorithm pickles, and the unpickled copy gives the same result.

:func:`check_equal_runs` is for a faster implementation of an existing algorithm (an entry
registered with ``reference=``): for the same seed its run must equal the reference's step by
step: every batch handed to ``evaluate`` bit for bit, the final population, the reported
front and the generator's final state.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import json
import os
import pickle
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.algorithm import Algorithm
from pymoo.core.problem import Problem
from pymoo.optimize import minimize
from pymoo.problems import get_problem as pymoo_problem

from ._registry import create, describe
from .bounds import outside_bounds
from .core.options import check_int
from .population import check_pop_size

__all__ = [
    "DEFAULT_PROBLEMS",
    "check_algorithm",
    "check_entry",
    "check_equal_runs",
    "check_reproducible_in_fresh_process",
    "run_digest",
]

AlgorithmFactory = Callable[..., Algorithm]

#: pymoo problems of the default contract: 2 objectives, constrained, 3 objectives
DEFAULT_PROBLEMS: tuple[str, ...] = ("zdt1", "tnk", "dtlz2")
_CHILD_TIMEOUT_S = 900.0


# --------------------------------------------------------------------------------------------
# public checks


def check_algorithm(
    factory: AlgorithmFactory,
    *,
    problems: Sequence[str | Problem] | None = None,
    budget: int = 530,
    pop_size: int = 40,
    seed: int = 3,
) -> None:
    """Check that ``factory(pop_size=pop_size)`` builds an optimiser meeting the contract.

    ``problems`` are pymoo problem names (``pymoo.problems.get_problem``) or ``Problem``
    objects; default :data:`DEFAULT_PROBLEMS`. Bounds, budget and front are checked on each;
    reproducibility, seed sensitivity and pickling on the first constrained one (else the
    first), with ``seed`` and ``seed + 1``. The default ``budget`` is not a multiple of
    ``pop_size``, so the last generation must be cut or skipped.

    Raises ``AssertionError`` naming the factory and the failure; ``ValueError`` for invalid
    arguments of the check itself.
    """
    _check_algorithm(factory, _factory_label(factory), problems, budget, pop_size, seed)


def check_entry(
    name: str,
    *,
    problems: Sequence[str | Problem] | None = None,
    budget: int = 530,
    pop_size: int = 40,
    seed: int = 3,
) -> None:
    """Check the registered optimiser ``name``: it has a description and a ``pop_size``
    option, and ``functools.partial(algorithms.create, name)`` passes :func:`check_algorithm`.

    The entry is built with ``pop_size`` (other options at their defaults), whatever its tags.
    An unknown ``name`` raises ``ValueError`` listing the registered ones.
    """
    entry = describe(name)
    label = f"algorithm {name!r} ({_factory_label(entry.factory)})"
    if not entry.description.strip():
        raise AssertionError(f"{label}: the entry has no description (register(description=...))")
    if "pop_size" not in entry.options:
        raise AssertionError(
            f"{label}: the entry has no pop_size option (options: {', '.join(entry.options)})"
        )
    factory = functools.partial(create, name)
    _check_algorithm(factory, label, problems, budget, pop_size, seed)


def run_digest(
    factory: AlgorithmFactory,
    *,
    problem: str | Problem = "tnk",
    budget: int = 530,
    pop_size: int = 40,
    seed: int = 3,
) -> str:
    """SHA-256 (hex) of the result of one
    ``minimize(problem, factory(pop_size=pop_size), ("n_eval", budget), seed=seed)``: shapes
    and bytes of the front (``res.X``, ``res.F``, ``res.G``) and of the last population's X
    and F (``res.pop``).

    Equal digests mean bit-identical results; compare them across processes or machines.
    """
    _check_arguments(budget, pop_size, seed)
    label = _factory_label(factory)
    prob, prob_name = _resolve_problem(problem)
    return _digest(_run(factory, label, prob, prob_name, budget, pop_size, seed))


def check_reproducible_in_fresh_process(
    import_path: str,
    *,
    seed: int = 3,
    problem: str = "tnk",
    budget: int = 530,
    pop_size: int = 40,
) -> None:
    """Check that the factory at ``import_path`` (``"package.module:callable"``, attributes
    dotted after the colon) gives the same :func:`run_digest` in this process and in a fresh
    Python.

    The fresh process is ``sys.executable`` with this process's ``sys.path`` as
    ``PYTHONPATH``, the same working directory, and ``PYTHONHASHSEED`` unset (so a factory
    that seeds from ``hash()`` of a string is caught). ``problem`` is a pymoo problem name.
    Costs one interpreter start plus two runs.
    """
    _check_arguments(budget, pop_size, seed)
    if not isinstance(problem, str):
        raise ValueError(f"problem={problem!r} must be a pymoo problem name in a fresh process")
    factory = _load(import_path)
    here = run_digest(factory, problem=problem, budget=budget, pop_size=pop_size, seed=seed)
    request = {
        "import_path": import_path,
        "problem": problem,
        "budget": budget,
        "pop_size": pop_size,
        "seed": seed,
    }
    there = _run_child(request, label=import_path)
    if there != here:
        raise AssertionError(
            f"{import_path}: seed {seed} on {problem} gives a different result in a fresh Python "
            f"process (digest {there[:12]}…) than in this one ({here[:12]}…): the algorithm "
            "depends on state outside the seed (global RNG, hash(), time, iteration order)"
        )


def check_equal_runs(
    reference: AlgorithmFactory,
    candidate: AlgorithmFactory,
    problem: str | Problem,
    seeds: Sequence[int],
    budget: int,
) -> None:
    """For each seed, run ``reference()`` and ``candidate()`` (factories called without
    arguments) on ``problem`` under ``minimize(..., ("n_eval", budget), seed=seed)`` and fail at
    the first difference: the number of ``evaluate`` calls, any batch of positions (bit for
    bit), the final population's X or F, the reported front's X or F, or the state the
    generator ends in (a draw more or fewer). The message names the problem, seed and batch."""
    chosen, name = _resolve_problem(problem)
    for seed in seeds:
        ref, ref_res = _recorded_run(reference(), chosen, seed, budget)
        new, new_res = _recorded_run(candidate(), chosen, seed, budget)
        where = f"{name}, seed {seed}"
        if len(new.x) != len(ref.x):
            raise AssertionError(f"{where}: {len(new.x)} batches, the reference made {len(ref.x)}")
        for i, (a, b) in enumerate(zip(ref.x, new.x, strict=True)):
            if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
                raise AssertionError(f"{where}: batch {i} differs")
        for what, want_pop, got_pop in (
            ("final population", ref_res.algorithm.pop, new_res.algorithm.pop),
            ("reported front", ref_res.opt, new_res.opt),
        ):
            for key in ("X", "F"):
                want, got = _pop_values(want_pop, key), _pop_values(got_pop, key)
                if want is None or got is None:
                    if want is not got:
                        raise AssertionError(f"{where}: {what} {key}: one run has none")
                elif not np.array_equal(want, got, equal_nan=True):
                    raise AssertionError(f"{where}: {what} {key} differs")
        if (
            new_res.algorithm.random_state.bit_generator.state
            != ref_res.algorithm.random_state.bit_generator.state
        ):
            raise AssertionError(f"{where}: the generators end in different states")


def _recorded_run(algorithm: Algorithm, problem: Problem, seed: int, budget: int) -> Any:
    recording = _Recording(problem)
    return recording, minimize(recording, algorithm, ("n_eval", budget), seed=seed)


def _pop_values(pop: Any, key: str) -> np.ndarray | None:
    return None if pop is None or len(pop) == 0 else np.asarray(pop.get(key), dtype=float)


# --------------------------------------------------------------------------------------------
# the contract


class _Recording(Problem):
    """Delegates to ``inner`` and keeps a copy of every evaluated X and F row."""

    def __init__(self, inner: Problem) -> None:
        super().__init__(
            n_var=inner.n_var,
            n_obj=inner.n_obj,
            n_ieq_constr=inner.n_ieq_constr,
            n_eq_constr=inner.n_eq_constr,
            xl=inner.xl,
            xu=inner.xu,
        )
        self.inner = inner
        self.x: list[np.ndarray] = []
        self.f: list[np.ndarray] = []

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        self.x.append(np.array(x, dtype=float, copy=True))
        res = self.inner.evaluate(x, return_as_dictionary=True)
        out["F"] = res["F"]
        self.f.append(np.array(res["F"], dtype=float, copy=True))
        if self.n_ieq_constr:
            out["G"] = res["G"]
        if self.n_eq_constr:
            out["H"] = res["H"]


def _check_algorithm(
    factory: AlgorithmFactory,
    label: str,
    problems: Sequence[str | Problem] | None,
    budget: int,
    pop_size: int,
    seed: int,
) -> None:
    _check_arguments(budget, pop_size, seed)
    if not callable(factory):
        raise ValueError(f"factory {factory!r} is not callable")
    chosen = [_resolve_problem(p) for p in (DEFAULT_PROBLEMS if problems is None else problems)]
    if not chosen:
        raise ValueError("problems must name at least one problem")

    digests = {}
    for problem, name in chosen:
        _check_run(factory, label, problem, name, budget, pop_size, seed)
        # on every problem: hidden randomness often shows only once an archive overflows
        digests[name] = _digest(_run(factory, label, problem, name, budget, pop_size, seed))
        again = _digest(_run(factory, label, problem, name, budget, pop_size, seed))
        if again != digests[name]:
            raise AssertionError(
                f"{label}: {name}: two runs with seed {seed} gave different results in one "
                "process: the algorithm uses randomness outside algorithm.random_state (or "
                "other hidden state)"
            )

    problem, name = next(((p, n) for p, n in chosen if p.n_ieq_constr), chosen[0])
    where = f"{label}: {name}"
    first = digests[name]
    other = _digest(_run(factory, label, problem, name, budget, pop_size, seed + 1))
    if other == first:
        raise AssertionError(
            f"{where}: seeds {seed} and {seed + 1} gave bit-identical results: the algorithm "
            "ignores the seed passed to minimize()"
        )

    fresh = _build(factory, label, pop_size)
    try:
        blob = pickle.dumps(fresh)
    except Exception as exc:
        raise AssertionError(
            f"{label}: the fresh algorithm does not pickle ({type(exc).__name__}: {exc}); "
            "keep lambdas, local classes and open resources out of its attributes"
        ) from exc
    copy = pickle.loads(blob)
    if _digest(_run(lambda **_: copy, label, problem, name, budget, pop_size, seed)) != first:
        raise AssertionError(
            f"{where}: the unpickled algorithm gives a different result from a freshly built one"
        )


def _check_run(
    factory: AlgorithmFactory,
    label: str,
    problem: Problem,
    name: str,
    budget: int,
    pop_size: int,
    seed: int,
) -> None:
    where = f"{label}: {name}"
    recording = _Recording(problem)
    res = _run(factory, label, recording, name, budget, pop_size, seed)
    if not recording.x:
        raise AssertionError(f"{where}: nothing was evaluated within the budget of {budget}")
    seen_x = np.vstack(recording.x)
    seen_f = np.vstack(recording.f)
    n_eval = len(seen_x)

    xl = np.asarray(problem.xl, dtype=float)
    xu = np.asarray(problem.xu, dtype=float)
    outside = outside_bounds(seen_x, xl, xu)
    if outside.any():
        row, col = (int(v) for v in np.argwhere(outside)[0])
        raise AssertionError(
            f"{where}: evaluated x[{col}] = {float(seen_x[row, col])!r} outside its bounds "
            f"[{float(xl[col])!r}, {float(xu[col])!r}] (evaluation {row + 1} of {n_eval}; "
            f"{int(outside.any(axis=1).sum())} points out of bounds)"
        )
    if n_eval > budget:
        raise AssertionError(
            f"{where}: evaluated {n_eval} points, more than the budget of {budget}: the last "
            "generation must be cut to what is left, or skipped"
        )
    if n_eval < budget - pop_size:
        raise AssertionError(
            f"{where}: evaluated only {n_eval} points of a budget of {budget} (at least "
            f"{budget - pop_size} = budget - pop_size expected)"
        )

    if res.F is None:  # allowed where a feasible point may not have been kept or found
        if not problem.n_ieq_constr:
            raise AssertionError(f"{where}: reported no front on an unconstrained problem")
        return

    f = np.atleast_2d(np.asarray(res.F, dtype=float))
    x = np.atleast_2d(np.asarray(res.X, dtype=float))
    if f.shape[1] != problem.n_obj or x.shape != (len(f), problem.n_var):
        raise AssertionError(
            f"{where}: reported F of shape {f.shape} and X of shape {x.shape}; expected "
            f"(k, {problem.n_obj}) and (k, {problem.n_var})"
        )
    if problem.n_ieq_constr:
        if res.G is None:
            raise AssertionError(f"{where}: reported a front without G on a constrained problem")
        g = np.atleast_2d(np.asarray(res.G, dtype=float))
        bad = ~(g <= 0).all(axis=1)
        if bad.any():
            raise AssertionError(
                f"{where}: reported {int(bad.sum())} infeasible points (first: G = "
                f"{g[bad][0].tolist()}); only points with every G <= 0 belong to the front"
            )

    kept = is_nondominated(f)
    if not kept.all():
        raise AssertionError(
            f"{where}: the reported front of {len(f)} points contains {int((~kept).sum())} "
            f"dominated or duplicated points (first: F = {f[~kept][0].tolist()})"
        )

    evaluated: dict[bytes, list[int]] = {}
    for i, row in enumerate(np.ascontiguousarray(seen_x)):
        evaluated.setdefault(row.tobytes(), []).append(i)
    for i, row in enumerate(np.ascontiguousarray(x)):
        rows = evaluated.get(row.tobytes())
        if rows is None:
            raise AssertionError(
                f"{where}: reported point {i} (X = {row.tolist()}) was never evaluated"
            )
        if not any(np.array_equal(seen_f[r], f[i]) for r in rows):
            raise AssertionError(
                f"{where}: reported point {i} has F = {f[i].tolist()} but was evaluated to "
                f"F = {seen_f[rows[0]].tolist()}"
            )


# --------------------------------------------------------------------------------------------
# helpers


def _check_arguments(budget: int, pop_size: int, seed: int) -> None:
    check_int("budget", budget)
    check_pop_size(pop_size)
    check_int("seed", seed, 0)


def _resolve_problem(problem: str | Problem) -> tuple[Problem, str]:
    if isinstance(problem, str):
        return pymoo_problem(problem), problem
    if isinstance(problem, Problem):
        return problem, type(problem).__name__
    raise ValueError(f"problem {problem!r} is neither a pymoo problem name nor a pymoo Problem")


def _factory_label(factory: Any) -> str:
    """``module.qualname`` of a factory; a partial shows its bound arguments."""
    if isinstance(factory, functools.partial):
        bound = [repr(a) for a in factory.args]
        bound += [f"{k}={v!r}" for k, v in factory.keywords.items()]
        return f"{_factory_label(factory.func)}({', '.join(bound)})"
    qualname = getattr(factory, "__qualname__", None)
    if qualname is None:
        return repr(factory)
    module = getattr(factory, "__module__", None)
    return f"{module}.{qualname}" if module else str(qualname)


def _build(factory: AlgorithmFactory, label: str, pop_size: int) -> Algorithm:
    try:
        algorithm = factory(pop_size=pop_size)
    except Exception as exc:
        raise AssertionError(
            f"{label}: factory(pop_size={pop_size}) raised {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(algorithm, Algorithm):
        raise AssertionError(
            f"{label}: factory(pop_size={pop_size}) returned {type(algorithm).__name__}, "
            "not a pymoo Algorithm"
        )
    return algorithm


def _run(
    factory: AlgorithmFactory,
    label: str,
    problem: Problem,
    name: str,
    budget: int,
    pop_size: int,
    seed: int,
) -> Any:
    algorithm = _build(factory, label, pop_size)
    try:
        return minimize(problem, algorithm, ("n_eval", budget), seed=seed)
    except Exception as exc:
        raise AssertionError(
            f"{label}: {name}: minimize(..., ('n_eval', {budget}), seed={seed}) raised "
            f"{type(exc).__name__}: {exc}"
        ) from exc


def _digest(res: Any) -> str:
    pop = getattr(res, "pop", None)
    parts = {key: getattr(res, key, None) for key in ("X", "F", "G")}
    for key in ("X", "F"):  # the last population too: a front may be empty
        parts[f"pop.{key}"] = None if pop is None or len(pop) == 0 else pop.get(key)
    h = hashlib.sha256()
    for key, value in parts.items():
        if value is None:
            h.update(f"{key}:none;".encode())
            continue
        arr = np.ascontiguousarray(np.asarray(value, dtype=float))
        h.update(f"{key}:{arr.shape};".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def _load(import_path: str) -> AlgorithmFactory:
    module_name, sep, qualname = import_path.partition(":")
    if not sep or not module_name or not qualname:
        raise ValueError(f"import path {import_path!r} must look like 'package.module:callable'")
    obj: Any = importlib.import_module(module_name)
    reached = module_name
    for part in qualname.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(
                f"import path {import_path!r}: {reached} has no attribute {part!r}"
            ) from None
        reached = f"{reached}.{part}"
    if not callable(obj):
        raise ValueError(f"import path {import_path!r} names {obj!r}, which is not callable")
    factory: AlgorithmFactory = obj
    return factory


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p or os.getcwd() for p in sys.path)
    env.pop("PYTHONHASHSEED", None)
    return env


_CHILD_CODE = "import sys; from algorithms.testing import _child_main; _child_main(sys.argv[1])"


def _run_child(request: dict[str, Any], *, label: str) -> str:
    try:
        done = subprocess.run(
            [sys.executable, "-c", _CHILD_CODE, json.dumps(request)],
            capture_output=True,
            text=True,
            env=_child_env(),
            cwd=os.getcwd(),
            timeout=_CHILD_TIMEOUT_S,
        )
    except subprocess.TimeoutExpired as exc:
        raise AssertionError(
            f"{label}: the fresh process did not finish within {_CHILD_TIMEOUT_S:g} s"
        ) from exc
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        tail = "\n".join(done.stderr.strip().splitlines()[-15:])
        raise AssertionError(
            f"{label}: the fresh process failed (exit code {done.returncode}):\n{tail}"
        )
    digest = json.loads(lines[-1])["digest"]
    return str(digest)


def _child_main(request_json: str) -> None:
    """Entry point of the fresh process: print ``{"digest": ...}`` as the last line."""
    request = json.loads(request_json)
    factory = _load(request["import_path"])
    digest = run_digest(
        factory,
        problem=request["problem"],
        budget=request["budget"],
        pop_size=request["pop_size"],
        seed=request["seed"],
    )
    print(json.dumps({"digest": digest}))
