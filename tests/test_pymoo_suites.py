"""The WFG, MW, DAS-CMOP and (D)C-DTLZ entries: pymoo's own numbers, right shapes, and fronts
checked against the problems' definitions (never against the code under test).

Independent facts used: the WFG front shapes of Huband et al. (2006) (concave sphere scaled by
``S_i = 2 i`` for WFG4-9, the hyperplane ``sum f_i / S_i = 1`` for WFG3, the convex/mixed and
convex/disconnected curves of WFG1 and WFG2 for 2 objectives), the C-DTLZ constraints as
functions of ``F`` (Jain and Deb 2014), and for MW1 decision vectors built by hand to attain
its front (``g = 1`` at the distance optimum).
"""

from __future__ import annotations

import math
import socket
import urllib.request
from typing import Any

import moocore
import numpy as np
import pytest
from pymoo.problems.many import cdtlz, dcdtlz, wfg
from pymoo.problems.multi import dascmop, mw

import problems
from problems.suites import DASCMOP_DIFFICULTY, HAS_FRONT

#: each new entry with its default options, and pymoo's class built the same way
PYMOO: dict[str, Any] = {}
for _i in range(1, 10):
    PYMOO[f"wfg{_i}"] = lambda i=_i: getattr(wfg, f"WFG{i}")(n_var=24, n_obj=3, k=4)
    PYMOO[f"dascmop{_i}"] = lambda i=_i: getattr(dascmop, f"DASCMOP{i}")(DASCMOP_DIFFICULTY)
for _i in range(1, 15):
    if _i in (4, 8, 14):
        PYMOO[f"mw{_i}"] = lambda i=_i: getattr(mw, f"MW{i}")(n_var=15, n_obj=3)
    else:
        PYMOO[f"mw{_i}"] = lambda i=_i: getattr(mw, f"MW{i}")(n_var=15)
for _name in ("C1DTLZ1", "C1DTLZ3", "C2DTLZ2", "C3DTLZ1"):
    PYMOO[_name.lower()] = lambda n=_name: getattr(cdtlz, n)(n_var=12, n_obj=3)
PYMOO["c3dtlz4"] = lambda: cdtlz.C3DTLZ4(n_var=7, n_obj=3)
for _name in ("DC1DTLZ1", "DC1DTLZ3", "DC2DTLZ1", "DC2DTLZ3", "DC3DTLZ1", "DC3DTLZ3"):
    PYMOO[_name.lower()] = lambda n=_name: getattr(dcdtlz, n)(n_var=12, n_obj=3)

NEW = sorted(PYMOO)
#: non-default options, each with pymoo's class built to match
VARIANTS = [
    ("wfg1", {"n_obj": 2}, lambda: wfg.WFG1(n_var=24, n_obj=2, k=4)),
    ("wfg2", {"n_obj": 4, "n_var": 12}, lambda: wfg.WFG2(n_var=12, n_obj=4, k=6)),
    ("wfg9", {"n_obj": 3, "k": 6, "n_var": 10}, lambda: wfg.WFG9(n_var=10, n_obj=3, k=6)),
    ("mw4", {"n_obj": 5}, lambda: mw.MW4(n_var=17, n_obj=5)),
    ("mw2", {"n_var": 4}, lambda: mw.MW2(n_var=4)),
    ("dascmop7", {"difficulty": [0.0, 1.0, 0.5]}, lambda: dascmop.DASCMOP7((0.0, 1.0, 0.5))),
    ("c2dtlz2", {"n_obj": 5}, lambda: cdtlz.C2DTLZ2(n_var=14, n_obj=5)),
]


def _population(problem: Any, n: int = 64, seed: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(problem.xl, problem.xu, size=(n, problem.n_var))


def _both(ours: Any, theirs: Any, n: int = 64) -> None:
    x = _population(ours, n)
    mine = ours.evaluate(x.copy(), return_as_dictionary=True)
    ref = theirs.evaluate(x.copy(), return_as_dictionary=True)
    assert mine["F"].shape == (n, ours.n_obj)
    assert np.isfinite(mine["F"]).all()
    assert np.array_equal(mine["F"], ref["F"])  # bit for bit: pymoo's own _evaluate
    if ours.n_ieq_constr:
        assert mine["G"].shape == (n, ours.n_ieq_constr)
        assert np.isfinite(mine["G"]).all()
        assert np.array_equal(mine["G"], ref["G"])
    assert (ours.n_var, ours.n_obj, ours.n_ieq_constr) == (
        theirs.n_var,
        theirs.n_obj,
        theirs.n_ieq_constr,
    )
    assert np.array_equal(ours.xl, theirs.xl) and np.array_equal(ours.xu, theirs.xu)


@pytest.mark.parametrize("name", NEW)
def test_each_new_problem_evaluates_as_pymoos_class(name: str) -> None:
    ours = problems.get_problem(name)
    assert type(ours) is not type(PYMOO[name]())  # a subclass (for the front), not pymoo's
    assert isinstance(ours, type(PYMOO[name]()))
    _both(ours, PYMOO[name]())


@pytest.mark.parametrize(("name", "options", "theirs"), VARIANTS, ids=[v[0] for v in VARIANTS])
def test_options_reach_pymoos_class(name: str, options: dict[str, Any], theirs: Any) -> None:
    _both(problems.get_problem(name, **options), theirs())


def test_the_entries_say_which_have_a_front_and_those_without_return_none() -> None:
    for name in NEW:
        entry = problems.describe(name)
        front = problems.get_problem(name).pareto_front()
        assert entry.analytic_front == (name in HAS_FRONT) == (front is not None), name
    # the downloads of pymoo, and the constrained DTLZ whose inherited front is not theirs
    none = {f"mw{i}" for i in (5, 7, 9, 10, 11, 13, 14)} | {f"dascmop{i}" for i in range(1, 10)}
    none |= {"c3dtlz1"} | {n for n in NEW if n.startswith("dc")}
    assert none == set(NEW) - HAS_FRONT


def test_no_front_touches_the_network(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: Any, **kwargs: Any) -> None:
        raise AssertionError("network access")

    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(urllib.request, "urlopen", refuse)
    for name in NEW:
        problems.get_problem(name).pareto_front()


@pytest.mark.parametrize("n_obj", [2, 3, 5])
@pytest.mark.parametrize("i", range(4, 10))
def test_wfg4_to_9_fronts_are_the_scaled_unit_sphere(i: int, n_obj: int) -> None:
    p = problems.get_problem(f"wfg{i}", n_obj=n_obj)
    front = p.pareto_front()
    scale = 2.0 * np.arange(1, n_obj + 1)
    assert np.allclose(np.sum((front / scale) ** 2, axis=1), 1.0, atol=1e-12)
    assert np.allclose(front.max(axis=0), scale) and np.allclose(front.min(axis=0), 0.0)
    # pymoo's own optimal decision vectors land on that sphere: it is this problem's front
    k = p.k
    positions = np.random.default_rng(3).random((200, k))
    f = p.evaluate(p._positional_to_optimal(positions), return_values_of=["F"])
    assert np.allclose(np.sum((f / scale) ** 2, axis=1), 1.0, atol=1e-6)


def test_wfg3_front_is_the_hyperplane_through_s() -> None:
    front = problems.get_problem("wfg3").pareto_front()
    assert np.allclose(np.sum(front / np.array([2.0, 4.0, 6.0]), axis=1), 1.0, atol=1e-9)


def _wfg_curve(kind: str, x: np.ndarray) -> np.ndarray:
    """Huband et al.'s 2-objective shapes, ``(f1, f2) = (2 h1, 4 h2)``."""
    h1 = 1.0 - np.cos(0.5 * np.pi * x)
    if kind == "wfg1":  # mixed, A = 5, alpha = 1
        h2 = 1.0 - x - np.cos(10.0 * np.pi * x + 0.5 * np.pi) / (10.0 * np.pi)
    else:  # disconnected, A = 5, alpha = beta = 1
        h2 = 1.0 - x * np.cos(5.0 * np.pi * x) ** 2
    return np.column_stack([2.0 * h1, 4.0 * h2])


@pytest.mark.parametrize("name", ["wfg1", "wfg2"])
def test_wfg1_and_wfg2_fronts_lie_on_their_shapes_and_are_not_dominated_by_them(
    name: str,
) -> None:
    front = problems.get_problem(name, n_obj=2).pareto_front()
    x = 2.0 / np.pi * np.arccos(np.clip(1.0 - front[:, 0] / 2.0, -1.0, 1.0))
    on = _wfg_curve(name, x)
    assert np.allclose(on[:, 1], front[:, 1], atol=1e-9)
    dense = _wfg_curve(name, np.linspace(0.0, 1.0, 200_001))
    # a sampled front: near the ends of WFG2's pieces a point may be beaten by a hair
    better = np.all(dense[None, :, :] < front[:, None, :] - 3e-4, axis=2).any(axis=1)
    assert not better.any()
    assert len(front) >= 200


def test_wfg_options_are_refused_with_the_rule() -> None:
    with pytest.raises(ValueError, match=r"option 'k' must be a multiple of n_obj - 1 = 2"):
        problems.get_problem("wfg4", k=5)
    with pytest.raises(ValueError, match=r"option 'k' must be an integer in \[4"):
        problems.get_problem("wfg4", n_obj=2, k=2)
    with pytest.raises(ValueError, match=r"n_var > k = 4"):
        problems.get_problem("wfg4", n_var=4)
    with pytest.raises(ValueError, match=r"even number of distance variables.*n_var = 26"):
        problems.get_problem("wfg2", n_var=25)


def test_dascmop_difficulty_is_checked() -> None:
    for bad in ([0.5, 0.5], [0.5, 2.0, 0.5], "hard", [True, 0.5, 0.5], 3):
        with pytest.raises(ValueError, match=r"option 'difficulty' must be three numbers"):
            problems.get_problem("dascmop1", difficulty=bad)


def test_mw_and_cdtlz_options_are_checked() -> None:
    with pytest.raises(ValueError, match=r"option 'n_var' must be an integer in \[3"):
        problems.get_problem("mw1", n_var=2)
    with pytest.raises(ValueError, match=r"option 'n_obj' must be an integer in \[2, 15\]"):
        problems.get_problem("mw8", n_obj=1)
    with pytest.raises(ValueError, match=r"option 'n_var' must be an integer in \[3"):
        problems.get_problem("c1dtlz1", n_var=2)


def test_mw1_front_is_attained_by_hand_built_optimal_vectors() -> None:
    """MW1: f1 = x1, f2 = g (1 - 0.85 x1 / g) with g = 1 where every distance variable
    ``x_i`` (i = 2..n) satisfies ``x_i**(n-2) = 0.5 + (i-1) / (2 n)``."""
    p = problems.get_problem("mw1")
    front = p.pareto_front()
    d = p.n_var
    i = np.arange(1, d)
    distance = (0.5 + i / (2 * d)) ** (1.0 / (d - 2))
    x = np.column_stack([front[:, 0], np.tile(distance, (len(front), 1))])
    res = p.evaluate(x, return_as_dictionary=True)
    assert np.allclose(res["F"], front, atol=1e-12)
    assert (res["G"] <= 1e-12).all()  # feasible, so the front is reached


@pytest.mark.parametrize("name", ["c1dtlz1", "c1dtlz3", "c2dtlz2", "c3dtlz4"])
def test_cdtlz_fronts_are_feasible_and_where_their_definitions_put_them(name: str) -> None:
    p = problems.get_problem(name)
    front = p.pareto_front()
    constraint = {
        "c1dtlz1": lambda f: cdtlz.constraint_c1_linear(f),
        "c1dtlz3": lambda f: cdtlz.constraint_c1_spherical(f, p.r),
        "c2dtlz2": lambda f: cdtlz.constraint_c2(f, p.r),
        "c3dtlz4": lambda f: cdtlz.constraint_c3_spherical(f),
    }[name]
    g = np.asarray(constraint(front)).reshape(len(front), -1)
    assert (g <= 1e-9).all()
    if name == "c1dtlz1":
        assert np.allclose(front.sum(axis=1), 0.5)
    elif name in ("c1dtlz3", "c2dtlz2"):
        assert np.allclose(np.linalg.norm(front, axis=1), 1.0)
    else:  # C3: on the boundary of at least one constraint
        assert np.allclose(g.max(axis=1), 0.0, atol=1e-9)
    assert moocore.is_nondominated(front).all()


def test_a_short_nsga2_never_beats_a_provided_front() -> None:
    """A front that is too good would be undetectable; one that is wrong the other way shows
    as feasible points dominating it. A budget-limited NSGA-II must not dominate any front
    point by more than a small margin."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.optimize import minimize

    for name in ("mw2", "mw3", "mw4", "mw6", "mw8", "mw12", "wfg4", "c2dtlz2"):
        p = problems.get_problem(name)
        res = minimize(p, NSGA2(pop_size=60), ("n_eval", 6000), seed=1)
        pop = res.pop
        f, g = pop.get("F"), pop.get("G")
        feasible = f if g is None or g.size == 0 else f[(g <= 0).all(axis=1)]
        front = p.pareto_front()
        margin = 1e-3 * (front.max(axis=0) - front.min(axis=0) + 1.0)
        beats = np.all(feasible[:, None, :] < front[None, :, :] - margin, axis=2)
        assert not beats.any(), name


def test_every_new_problem_pickles_and_builds_fresh() -> None:
    import pickle

    for name in NEW:
        a, b = problems.get_problem(name), problems.get_problem(name)
        assert a is not b
        x = _population(a, 8)
        copy = pickle.loads(pickle.dumps(a))
        mine = a.evaluate(x, return_as_dictionary=True)
        theirs = copy.evaluate(x, return_as_dictionary=True)
        for key in ("F", "G") if a.n_ieq_constr else ("F",):
            assert np.array_equal(mine[key], theirs[key]), (name, key)
        assert np.array_equal(b.evaluate(x, return_as_dictionary=True)["F"], mine["F"])


def test_the_suites_hold_the_problems_in_order_with_default_options() -> None:
    expected = {
        "zdt": ["zdt1", "zdt2", "zdt3", "zdt4", "zdt6"],
        "dtlz": [f"dtlz{i}" for i in range(1, 8)],
        "wfg": [f"wfg{i}" for i in range(1, 10)],
        "mw": [f"mw{i}" for i in range(1, 15)],
        "dascmop": [f"dascmop{i}" for i in range(1, 10)],
        "cdtlz": "c1dtlz1 c1dtlz3 c2dtlz2 c3dtlz1 c3dtlz4".split()
        + "dc1dtlz1 dc1dtlz3 dc2dtlz1 dc2dtlz3 dc3dtlz1 dc3dtlz3".split(),
    }
    assert problems.suite_names()[: len(expected)] == list(expected)
    for suite, names in expected.items():
        members = problems.suite_members(suite)
        assert [m.problem for m in members] == names == [m.label for m in members]
        assert all(dict(m.options) == {} for m in members)
    assert math.fsum(len(v) for v in expected.values()) == 55
