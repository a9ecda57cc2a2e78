"""Contract checks for problem factories, for a plug-in's own tests (and for ours).

Every check is a plain function that returns ``None`` when the factory meets the contract and
raises ``AssertionError`` otherwise, with a message that names the factory and what failed.
Nothing here imports pytest, so the checks run under any test runner::

    # in a plug-in's tests/test_contract.py
    from problems.testing import check_problem
    from my_plugin import make_problem  # make_problem(**options) -> pymoo Problem

    def test_contract():
        check_problem(make_problem, options={"size": 3}, declared_options={"size": 5})

A *factory* takes keyword options and returns a pymoo ``Problem``. The contract, on ``n``
decision vectors drawn uniformly in ``[xl, xu]`` with ``numpy.random.default_rng(seed)``:

* ``xl`` and ``xu`` are finite, of shape ``(n_var,)``, with ``xl < xu``;
* ``_evaluate`` of a vectorised problem sets ``out["F"]`` of shape ``(n, n_obj)`` (and ``G``
  of shape ``(n, n_ieq_constr)`` when constrained) itself: pymoo would silently reshape a
  transposed array; ``evaluate`` returns finite ``F`` (and ``G``) of those shapes and leaves
  ``X`` unchanged;
* evaluations are deterministic: the same ``X`` twice, a second problem from the factory, and
  a pickled-and-unpickled copy all give identical ``F``/``G``;
* spelling the declared defaults out explicitly changes nothing (when they are given);
* a front from ``pareto_front()`` (when there is one) is computed offline, finite, of shape
  ``(k, n_obj)`` with ``k >= 1`` and non-dominated.

Costs: the factory is called three times and the problem evaluated six times on ``n`` points
(one built problem is reused where possible: trajectory problems compile on first use).
"""

from __future__ import annotations

import functools
import pickle
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from moocore import is_nondominated
from pymoo.core.problem import Problem

from algorithms.core.options import check_int

from ._registry import describe, get_problem

__all__ = ["check_entry", "check_problem"]

ProblemFactory = Callable[..., Problem]
Outputs = dict[str, np.ndarray]


def check_problem(
    factory: ProblemFactory,
    *,
    options: Mapping[str, Any] | None = None,
    n: int = 16,
    seed: int = 0,
    declared_options: Mapping[str, Any] | None = None,
    analytic_front: bool | None = None,
) -> None:
    """Check that ``factory(**options)`` builds a problem meeting the contract.

    ``declared_options`` (name → default, as ``register(options=...)`` declares them) enables
    the round trip: ``factory(**{**declared_options, **options})`` must evaluate exactly like
    ``factory(**options)`` (a default that depends on another option, as DTLZ's ``n_var`` on
    ``n_obj``, fails this when only the other option is given). ``analytic_front``: ``None``
    checks ``pareto_front()`` if it returns a front, ``True`` requires one, ``False`` does not
    call it.

    Raises ``AssertionError`` naming the factory and the failure; ``ValueError`` for invalid
    arguments of the check itself.
    """
    _check_problem(
        factory,
        _factory_label(factory),
        options=options,
        n=n,
        seed=seed,
        declared_options=declared_options,
        analytic_front=analytic_front,
    )


def check_entry(
    name: str, *, options: Mapping[str, Any] | None = None, n: int = 16, seed: int = 0
) -> None:
    """Check the registered problem ``name`` built with ``options`` (others at their defaults).

    The entry must have a description; ``functools.partial(problems.get_problem, name)`` must
    pass :func:`check_problem` with the entry's declared options for the round trip, and
    ``pareto_front()`` is required (and checked) exactly when ``entry.analytic_front``. An
    unknown ``name`` raises ``ValueError`` listing the registered ones.
    """
    entry = describe(name)
    label = f"problem {name!r} ({_factory_label(entry.factory)})"
    if not entry.description.strip():
        raise AssertionError(f"{label}: the entry has no description (register(description=...))")
    _check_problem(
        functools.partial(get_problem, name),
        label,
        options=options,
        n=n,
        seed=seed,
        declared_options=entry.options,
        analytic_front=entry.analytic_front,
    )


# --------------------------------------------------------------------------------------------
# the contract


def _check_problem(
    factory: ProblemFactory,
    label: str,
    *,
    options: Mapping[str, Any] | None,
    n: int,
    seed: int,
    declared_options: Mapping[str, Any] | None,
    analytic_front: bool | None,
) -> None:
    if not callable(factory):
        raise ValueError(f"factory {factory!r} is not callable")
    check_int("n", n)
    check_int("seed", seed, 0)
    opts = dict(options or {})
    shown = _call_text(opts)

    problem = _build(factory, label, opts)
    x = _sample(problem, label, shown, n, seed)
    if not problem.elementwise:
        _check_raw_shapes(problem, label, x)

    first = _evaluate(problem, label, x, "evaluate(X)")
    again = _evaluate(problem, label, x, "a second evaluate(X)")
    _same(label, first, again, "two evaluations of the same X", "evaluations must be deterministic")

    second = _build(factory, label, opts)
    _same_shape(label, problem, second, f"a second {shown}")
    _same(
        label,
        first,
        _evaluate(second, label, x, "evaluate(X) of the second build"),
        f"a second {shown}",
        "two builds with the same options must evaluate alike (draw nothing at build time)",
    )

    try:
        blob = pickle.dumps(problem)
    except Exception as exc:
        raise AssertionError(
            f"{label}: the built problem does not pickle ({type(exc).__name__}: {exc}); "
            "keep lambdas, compiled handles and open resources out of its state, or rebuild "
            "them in __setstate__"
        ) from exc
    copy = pickle.loads(blob)
    _same(
        label,
        first,
        _evaluate(copy, label, x, "evaluate(X) of the unpickled problem"),
        "the unpickled problem",
        "pickling must keep everything evaluate() depends on",
    )

    if declared_options is not None:
        explicit = {**dict(declared_options), **opts}
        spelled = _build(factory, label, explicit)
        what = "building with the declared defaults spelled out"
        _same_shape(label, problem, spelled, what)
        _same(
            label,
            first,
            _evaluate(spelled, label, x, "evaluate(X) with the declared defaults spelled out"),
            what,
            "a declared default is not the value the factory applies",
        )

    if analytic_front is not False:
        _check_front(problem, label, required=bool(analytic_front))


def _sample(problem: Problem, label: str, shown: str, n: int, seed: int) -> np.ndarray:
    n_var = problem.n_var
    if isinstance(n_var, bool) or not isinstance(n_var, int | np.integer) or n_var < 1:
        raise AssertionError(f"{label}: {shown} has n_var={n_var!r}; expected an integer >= 1")
    if not isinstance(problem.n_obj, int | np.integer) or problem.n_obj < 1:
        raise AssertionError(f"{label}: {shown} has n_obj={problem.n_obj!r}; expected >= 1")
    if problem.xl is None or problem.xu is None:
        raise AssertionError(f"{label}: {shown} has no bounds (xl and xu must be set)")
    xl = np.asarray(problem.xl, dtype=float)
    xu = np.asarray(problem.xu, dtype=float)
    if xl.shape != (n_var,) or xu.shape != (n_var,):
        raise AssertionError(
            f"{label}: xl has shape {xl.shape} and xu {xu.shape}; expected ({n_var},) each"
        )
    if not (np.isfinite(xl).all() and np.isfinite(xu).all()):
        raise AssertionError(f"{label}: the bounds xl, xu must be finite")
    if not (xl < xu).all():
        col = int(np.flatnonzero(~(xl < xu))[0])
        raise AssertionError(
            f"{label}: bound xl[{col}] = {float(xl[col])!r} is not below xu[{col}] = "
            f"{float(xu[col])!r}"
        )
    return np.random.default_rng(seed).uniform(xl, xu, size=(n, n_var))


def _check_raw_shapes(problem: Problem, label: str, x: np.ndarray) -> None:
    """Shapes as ``_evaluate`` sets them, before pymoo's formatting reshapes them."""
    out: dict[str, Any] = {}
    try:
        problem._evaluate(x.copy(), out)
    except Exception as exc:
        raise AssertionError(
            f"{label}: _evaluate(X, out) on {len(x)} points raised {type(exc).__name__}: {exc}"
        ) from exc
    for key, width in _expected_widths(problem).items():
        value = out.get(key)
        if value is None:
            raise AssertionError(f"{label}: _evaluate(X, out) did not set out[{key!r}]")
        arr = np.column_stack(value) if isinstance(value, list) else np.asarray(value)
        if arr.shape != (len(x), width):
            raise AssertionError(
                f"{label}: _evaluate sets out[{key!r}] of shape {arr.shape} for {len(x)} "
                f"points; expected ({len(x)}, {width}) (pymoo reshapes silently, so a "
                "transposed array would scramble the values)"
            )


def _expected_widths(problem: Problem) -> dict[str, int]:
    widths = {"F": int(problem.n_obj)}
    if problem.n_ieq_constr:
        widths["G"] = int(problem.n_ieq_constr)
    if problem.n_eq_constr:
        widths["H"] = int(problem.n_eq_constr)
    return widths


def _evaluate(problem: Problem, label: str, x: np.ndarray, what: str) -> Outputs:
    given = x.copy()
    try:
        out = problem.evaluate(given, return_as_dictionary=True)
    except Exception as exc:
        raise AssertionError(
            f"{label}: {what} on {len(x)} points raised {type(exc).__name__}: {exc}"
        ) from exc
    if not np.array_equal(given, x):
        raise AssertionError(f"{label}: {what} modified the decision vectors X it was given")
    result: Outputs = {}
    for key, width in _expected_widths(problem).items():
        value = out.get(key) if isinstance(out, dict) else None
        if value is None:
            raise AssertionError(f"{label}: {what} returned no {key}")
        arr = np.asarray(value, dtype=float)
        if arr.shape != (len(x), width):
            raise AssertionError(
                f"{label}: {what} returned {key} of shape {arr.shape}; expected ({len(x)}, {width})"
            )
        bad = ~np.isfinite(arr)
        if bad.any():
            row, col = (int(v) for v in np.argwhere(bad)[0])
            raise AssertionError(
                f"{label}: {what} returned non-finite {key}[{row}, {col}] = {float(arr[row, col])!r} "
                f"({int(bad.any(axis=1).sum())} of {len(x)} points) at X = {x[row].tolist()}"
            )
        result[key] = arr
    return result


def _same(label: str, expected: Outputs, got: Outputs, what: str, rule: str) -> None:
    for key, want in expected.items():
        have = got[key]
        if have.shape != want.shape:
            raise AssertionError(f"{label}: {what}: {key} has shape {have.shape}, not {want.shape}")
        differ = ~(have == want)
        if differ.any():
            rows = int(differ.any(axis=1).sum())
            delta = float(np.max(np.abs(have - want)))
            raise AssertionError(
                f"{label}: {what}: {key} differs on {rows} of {len(want)} points "
                f"(max |difference| {delta:.3g}); {rule}"
            )


def _same_shape(label: str, problem: Problem, other: Problem, what: str) -> None:
    mine = (problem.n_var, problem.n_obj, problem.n_ieq_constr, problem.n_eq_constr)
    theirs = (other.n_var, other.n_obj, other.n_ieq_constr, other.n_eq_constr)
    if mine != theirs:
        raise AssertionError(
            f"{label}: {what} builds a problem with (n_var, n_obj, n_ieq_constr, n_eq_constr) "
            f"= {theirs}, not {mine}: a declared default is not the one the factory applies"
        )
    same_bounds = np.array_equal(np.asarray(problem.xl), np.asarray(other.xl)) and (
        np.array_equal(np.asarray(problem.xu), np.asarray(other.xu))
    )
    if not same_bounds:
        raise AssertionError(f"{label}: {what} builds a problem with different bounds")


def _check_front(problem: Problem, label: str, *, required: bool) -> None:
    try:
        front = problem.pareto_front()
    except Exception as exc:
        raise AssertionError(
            f"{label}: pareto_front() raised {type(exc).__name__}: {exc} (it must be computed "
            "locally, without files or network)"
        ) from exc
    if front is None:
        if required:
            raise AssertionError(
                f"{label}: analytic_front=True (an analytic front is declared) but "
                "pareto_front() returned None"
            )
        return
    arr = np.asarray(front, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] != problem.n_obj:
        raise AssertionError(
            f"{label}: pareto_front() has shape {arr.shape}; expected (k, {problem.n_obj}), k >= 1"
        )
    if not np.isfinite(arr).all():
        raise AssertionError(f"{label}: pareto_front() contains non-finite values")
    kept = is_nondominated(arr)
    if not kept.all():
        raise AssertionError(
            f"{label}: pareto_front() has {int((~kept).sum())} of {len(arr)} points dominated or "
            f"duplicated (first: {arr[~kept][0].tolist()})"
        )


# --------------------------------------------------------------------------------------------
# helpers


def _build(factory: ProblemFactory, label: str, options: Mapping[str, Any]) -> Problem:
    try:
        problem = factory(**options)
    except Exception as exc:
        raise AssertionError(
            f"{label}: {_call_text(options)} raised {type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(problem, Problem):
        raise AssertionError(
            f"{label}: {_call_text(options)} returned {type(problem).__name__}, not a pymoo Problem"
        )
    return problem


def _call_text(options: Mapping[str, Any]) -> str:
    if len(options) > 4:
        return f"factory(<{len(options)} options>)"
    return f"factory({', '.join(f'{k}={v!r}' for k, v in options.items())})"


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
