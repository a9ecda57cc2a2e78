"""What every array-native class shows around its run equals pymoo's: equality constraints in
``pop`` and ``opt``, a population assigned from outside, and a clear refusal of ask/tell."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest
from pymoo.core.problem import Problem
from pymoo.optimize import minimize

import algorithms
from algorithms.testing import check_equal_runs

NATIVE = [n for n in algorithms.names() if algorithms.describe(n).reference is not None]


class WithEquality(Problem):
    """Two objectives, one inequality and one equality constraint (|h| ≤ 1e-4 feasible), a
    fixed variable: pymoo's CV counts H, so must the native classes' pop and opt."""

    def __init__(self) -> None:
        xl, xu = np.zeros(4), np.ones(4)
        xu[2] = xl[2] = 0.5
        super().__init__(n_var=4, n_obj=2, n_ieq_constr=1, n_eq_constr=1, xl=xl, xu=xu)

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        out["F"] = np.column_stack([x[:, 0], 1.0 - np.sqrt(x[:, 0]) + x[:, 1]])
        out["G"] = (x[:, 0] + x[:, 3] - 1.5)[:, None]
        out["H"] = (x[:, 1] - x[:, 3])[:, None]


@pytest.mark.parametrize("name", NATIVE)
def test_equality_constraints_count_in_pop_and_opt(name: str) -> None:
    make = functools.partial(algorithms.create, name, pop_size=10)
    reference = functools.partial(algorithms.create_reference, name, pop_size=10)
    check_equal_runs(reference, make, WithEquality(), seeds=[0, 3], budget=53)
    res = minimize(WithEquality(), make(), ("n_eval", 60), seed=1)
    want = minimize(WithEquality(), reference(), ("n_eval", 60), seed=1)
    np.testing.assert_array_equal(res.algorithm.pop.get("CV"), want.algorithm.pop.get("CV"))
    assert (res.opt is None) == (want.opt is None)


@pytest.mark.parametrize("name", ["nsga2", "spea2", "random"])  # MOEA/D: one member per weight
def test_a_population_assigned_during_a_run_is_used(name: str) -> None:
    alg = algorithms.create(name, pop_size=12)
    alg.setup(WithEquality(), termination=("n_eval", 120), seed=0)
    alg.next()
    alg.next()
    kept = alg.pop[:5]
    alg.pop = kept
    assert len(alg.pop) == 5
    np.testing.assert_array_equal(alg.pop.get("X"), kept.get("X"))
    with pytest.raises(AttributeError, match="assign pop instead"):
        alg.opt = kept
    alg.next()  # the next generation starts from the assigned members
    assert alg.evaluator.n_eval > 24


@pytest.mark.parametrize("method", ["ask", "tell", "infill", "advance"])
def test_ask_tell_is_refused_with_the_way_out(method: str) -> None:
    alg = algorithms.create("nsga2", pop_size=10)
    with pytest.raises(NotImplementedError, match=r"algorithms\.create_reference"):
        getattr(alg, method)()
