"""Tests for ``problems.suites``: the ZDT/DTLZ factories and their locally computed fronts.

Expected values come from the problems' definitions and the literature, never from the code
under test: analytic front surfaces, points obtained by evaluating optimal decision vectors
with pymoo, closed-form hypervolumes and brute-force fronts from dense grids.
"""

from __future__ import annotations

import math
import re
import socket
import urllib.request
from collections.abc import Callable
from typing import Any

import moocore
import numpy as np
import pytest
from numpy.typing import NDArray
from pymoo.core.problem import Problem
from pymoo.problems import get_problem as pymoo_get_problem
from scipy.spatial import cKDTree

from problems.suites import suite_entries

Array = NDArray[np.float64]

ZDT = ["zdt1", "zdt2", "zdt3", "zdt4", "zdt6"]
DTLZ = [f"dtlz{i}" for i in range(1, 8)]
#: Distance variables per DTLZ problem (Deb et al. 2002): n_var = n_obj + k - 1.
DTLZ_K = {"dtlz1": 5, "dtlz7": 20} | {f"dtlz{i}": 10 for i in range(2, 7)}
CASES = [(name, 2) for name in ZDT] + [(name, m) for name in DTLZ for m in (2, 3)]
CASE_IDS = [f"{name}-{m}obj" for name, m in CASES]

# Literature values.
ZDT3_PIECES = [
    (0.0, 0.0830015349),
    (0.182228780, 0.2577623634),
    (0.4093136748, 0.4538821041),
    (0.6183967944, 0.6525117038),
    (0.8233317983, 0.8518328654),
]
ZDT6_F1_MIN = 0.2807753191
DTLZ7_PIECES = [(0.0, 0.251412), (0.631627, 0.859401)]

ENTRIES = {name: (factory, text, options) for name, factory, text, options in suite_entries()}


def build(name: str, n_obj: int = 2, **options: Any) -> Any:
    factory = ENTRIES[name][0]
    return factory(**options) if name in ZDT else factory(n_obj=n_obj, **options)


def dominated_mask(points: Array, by: Array, margin: float = 0.0) -> NDArray[np.bool_]:
    """For each row of ``points``: is some row of ``by`` better by more than ``margin``?

    With ``margin = 0`` this is Pareto dominance (no worse everywhere, better somewhere);
    with ``margin > 0`` a row of ``by`` must be better by more than ``margin`` everywhere.
    """
    out = np.zeros(len(points), dtype=bool)
    for i in range(0, len(points), 256):
        p = points[i : i + 256, None, :]
        if margin > 0:
            hit = np.all(by[None] < p - margin, axis=2)
        else:
            hit = np.all(by[None] <= p, axis=2) & np.any(by[None] < p, axis=2)
        out[i : i + 256] = hit.any(axis=1)
    return out


def in_pieces(values: Array, pieces: list[tuple[float, float]], tol: float) -> NDArray[np.bool_]:
    return np.any([(values >= a - tol) & (values <= b + tol) for a, b in pieces], axis=0)


def sample_pieces(
    rng: np.random.Generator, pieces: list[tuple[float, float]], shape: tuple[int, ...]
) -> Array:
    """Uniform values strictly inside the pieces (shrunk by 1e-3), pieces weighted by length."""
    inner = [(a + 1e-3, b - 1e-3) for a, b in pieces]
    lengths = np.array([b - a for a, b in inner])
    which = rng.choice(len(inner), size=shape, p=lengths / lengths.sum())
    lo = np.array([a for a, _ in inner])[which]
    return lo + rng.uniform(0.0, 1.0, size=shape) * lengths[which]


def optimal_decisions(name: str, problem: Any, n: int, rng: np.random.Generator) -> Array:
    """Decision vectors with the distance variables at their optimum, random positions.

    For ZDT3 and DTLZ7, whose optimal-distance surface is only partly Pareto optimal, the
    position variables are drawn inside the literature's optimal pieces.
    """
    m = problem.n_obj
    x = rng.uniform(0.0, 1.0, size=(n, problem.n_var))
    if name in ZDT:
        x[:, 1:] = 0.0  # g = 1 (ZDT4: x_i = 0 also minimises its Rastrigin term)
        if name == "zdt3":
            x[:, 0] = sample_pieces(rng, ZDT3_PIECES, (n,))
    elif name in ("dtlz6", "dtlz7"):
        x[:, m - 1 :] = 0.0  # g = sum x^0.1 = 0, resp. g = 1 + 9/k sum x = 1
        if name == "dtlz7":
            x[:, : m - 1] = sample_pieces(rng, DTLZ7_PIECES, (n, m - 1))
    else:
        x[:, m - 1 :] = 0.5  # g = 0 for DTLZ1-5
    return x


def dtlz5_ratios(n_obj: int) -> Array:
    """``f_i / f_1`` for ``i < M`` along DTLZ5's optimal curve, from pymoo's own evaluation."""
    problem = pymoo_get_problem("dtlz5", n_var=n_obj + 2, n_obj=n_obj)
    x = np.full((1, n_obj + 2), 0.5)
    x[0, 0] = 0.3
    f = problem.evaluate(x)[0]
    return f[: n_obj - 1] / f[0]


def surface_residual(name: str, f: Array) -> float:
    """Largest violation by the rows of ``f`` of the analytic front surface and its domain."""
    m = f.shape[1]
    f1 = np.clip(f[:, 0], 0.0, None)
    if name in ("zdt1", "zdt4"):
        res = f[:, 1] - (1.0 - np.sqrt(f1))
    elif name in ("zdt2", "zdt6"):
        res = f[:, 1] - (1.0 - f1**2)
    elif name == "zdt3":
        res = f[:, 1] - (1.0 - np.sqrt(f1) - f1 * np.sin(10.0 * np.pi * f1))
    elif name == "dtlz1":
        res = f.sum(axis=1) - 0.5
    elif name == "dtlz7":
        head, g = f[:, :-1], 1.0
        h = m - np.sum(head / (1.0 + g) * (1.0 + np.sin(3.0 * np.pi * head)), axis=1)
        res = f[:, -1] - (1.0 + g) * h
    else:
        res = np.linalg.norm(f, axis=1) - 1.0
        if name in ("dtlz5", "dtlz6"):
            along = f[:, : m - 1] - f[:, :1] * dtlz5_ratios(m)
            res = np.concatenate([res, along.ravel()])
    worst = float(np.max(np.abs(res)))
    lo = ZDT6_F1_MIN - 1e-9 if name == "zdt6" else -1e-12
    hi = 1.0 + 1e-12 if name in ZDT else np.inf
    worst = max(worst, float(np.max(lo - f[:, 0], initial=0.0)))
    worst = max(worst, float(np.max(f[:, 0] - hi, initial=0.0)))
    worst = max(worst, float(np.max(-f, initial=0.0)) if name != "zdt3" else 0.0)
    return worst


# --------------------------------------------------------------------------------------------
# entries and factories


def test_entries_cover_the_suites() -> None:
    entries = suite_entries()
    # ZDT and DTLZ first, as before; the other pymoo problems follow (tests/test_pymoo_suites.py)
    assert [e[0] for e in entries][: len(ZDT + DTLZ)] == ZDT + DTLZ
    for name, factory, text, options in entries:
        assert callable(factory)
        assert text.strip() and "\n" not in text
        if name in ZDT + DTLZ:
            expected = {"n_var"} if name in ZDT else {"n_var", "n_obj"}
            assert set(options) == expected


@pytest.mark.parametrize("name", ZDT + DTLZ)
def test_builds_with_defaults(name: str) -> None:
    factory, _, options = ENTRIES[name]
    problem = factory()
    assert isinstance(problem, Problem)
    if name in ZDT:
        assert problem.n_obj == 2
        # the default is pymoo's own
        assert problem.n_var == options["n_var"] == pymoo_get_problem(name).n_var
    else:
        k = DTLZ_K[name]
        assert (problem.n_obj, problem.n_var) == (3, 3 + k - 1)
        assert options == {"n_var": 3 + k - 1, "n_obj": 3}
        assert factory(n_obj=5).n_var == 5 + k - 1
        assert factory(n_obj=4, n_var=9).n_var == 9
    same = factory(**options)
    assert (same.n_var, same.n_obj) == (problem.n_var, problem.n_obj)


@pytest.mark.parametrize(("name", "n_obj"), CASES, ids=CASE_IDS)
def test_evaluates_random_batch_like_pymoo(name: str, n_obj: int) -> None:
    problem = build(name, n_obj)
    rng = np.random.default_rng(7)
    x = rng.uniform(problem.xl, problem.xu, size=(64, problem.n_var))
    f = problem.evaluate(x)
    assert f.shape == (64, n_obj)
    assert np.all(np.isfinite(f))
    kwargs = {"n_var": problem.n_var} | ({} if name in ZDT else {"n_obj": n_obj})
    reference = pymoo_get_problem(name, **kwargs).evaluate(x)
    np.testing.assert_array_equal(f, reference)


# --------------------------------------------------------------------------------------------
# fronts


@pytest.mark.parametrize(("name", "n_obj"), CASES, ids=CASE_IDS)
def test_front_shape_nondominated_and_on_surface(name: str, n_obj: int) -> None:
    front = build(name, n_obj).pareto_front()
    assert front.ndim == 2 and front.shape[1] == n_obj
    if n_obj == 2:
        assert front.shape[0] == 1000
        assert np.all(np.diff(front[:, 0]) > 0)  # sorted by f1, as pymoo does
    else:
        assert 2000 <= front.shape[0] <= 10_000
    assert np.all(np.isfinite(front))
    assert len(np.unique(front, axis=0)) == len(front)
    assert not dominated_mask(front, front).any()
    assert surface_residual(name, front) < 1e-9


@pytest.mark.parametrize(("name", "n_obj"), CASES, ids=CASE_IDS)
def test_front_respects_n_pareto_points(name: str, n_obj: int) -> None:
    problem = build(name, n_obj)
    for n in (300, 50):
        front = problem.pareto_front(n_pareto_points=n)
        if n_obj == 2:
            assert front.shape == (n, 2)
        else:
            assert 0.8 * n <= front.shape[0] <= n
        assert surface_residual(name, front) < 1e-9
    # not pymoo's first-call-only cache: a new size is computed, a repeated one is stable
    assert problem.pareto_front().shape[0] > 300
    again = problem.pareto_front(n_pareto_points=50)
    again[:] = -1.0
    np.testing.assert_array_equal(problem.pareto_front(n_pareto_points=50), front)


@pytest.mark.parametrize(("name", "n_obj"), CASES, ids=CASE_IDS)
def test_optimal_points_are_not_dominated_by_and_lie_near_the_front(name: str, n_obj: int) -> None:
    problem = build(name, n_obj)
    rng = np.random.default_rng(11)
    points = problem.evaluate(optimal_decisions(name, problem, 300, rng))
    assert surface_residual(name, points) < 1e-9  # the optimum is what the test assumes
    front = problem.pareto_front()
    assert not dominated_mask(points, front, margin=1e-7).any()
    # front points are at most ~0.05 apart (DTLZ7's steep f3 with 70 values per axis)
    distance, _ = cKDTree(front).query(points)
    assert distance.max() < (0.005 if n_obj == 2 else 0.05)


def test_zdt3_and_zdt6_front_ranges_match_the_literature() -> None:
    zdt3 = build("zdt3").pareto_front()
    assert in_pieces(zdt3[:, 0], ZDT3_PIECES, 1e-6).all()
    for a, b in ZDT3_PIECES:  # every piece is sampled, up to both its ends
        inside = zdt3[(zdt3[:, 0] >= a - 1e-6) & (zdt3[:, 0] <= b + 1e-6), 0]
        assert len(inside) >= 10
        assert inside.max() == pytest.approx(b, abs=1e-6)
        assert inside.min() == pytest.approx(a, abs=5e-3)
    zdt6 = build("zdt6").pareto_front()
    assert zdt6[:, 0].min() == pytest.approx(ZDT6_F1_MIN, abs=1e-9)
    assert zdt6[:, 0].max() == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("n_obj", [2, 3])
def test_dtlz7_front_covers_all_pieces(n_obj: int) -> None:
    front = build("dtlz7", n_obj).pareto_front()
    head = front[:, :-1]
    assert in_pieces(head, DTLZ7_PIECES, 1e-5).all()
    region = (head > 0.5).astype(int) @ (2 ** np.arange(n_obj - 1))
    assert len(np.unique(region)) == 2 ** (n_obj - 1)


def brute_force_front(name: str, n_obj: int, per_axis: int) -> Array:
    """Non-dominated subset of a dense grid of positions, evaluated by pymoo, g optimal."""
    if name == "dtlz7":
        problem = pymoo_get_problem(name, n_var=n_obj, n_obj=n_obj)  # k = 1
    else:
        problem = pymoo_get_problem(name)
    axes = np.meshgrid(*[np.linspace(0.0, 1.0, per_axis)] * (n_obj - 1), indexing="ij")
    x = np.zeros((axes[0].size, problem.n_var))  # zero distance variables: g optimal
    x[:, : n_obj - 1] = np.column_stack([a.ravel() for a in axes])
    f = problem.evaluate(x)
    return f[moocore.is_nondominated(f)]


@pytest.mark.parametrize(
    ("name", "n_obj", "per_axis", "tol", "hv_points"),
    [
        ("zdt3", 2, 100_001, 0.005, 1000),
        ("dtlz7", 2, 100_001, 0.005, 1000),
        # f3 is steep (|df3/df1| up to ~6), so 70 values per axis are up to ~0.05 apart; the
        # hypervolume is compared at a density like the brute-force grid's
        ("dtlz7", 3, 401, 0.05, 40_000),
    ],
)
def test_disconnected_fronts_match_brute_force(
    name: str, n_obj: int, per_axis: int, tol: float, hv_points: int
) -> None:
    brute = brute_force_front(name, n_obj, per_axis)
    problem = build(name, n_obj)
    front = problem.pareto_front()
    # two-sided closeness: nothing spurious, no piece missing
    assert cKDTree(brute).query(front)[0].max() < tol
    assert cKDTree(front).query(brute)[0].max() < tol
    ref = np.maximum(front.max(axis=0), brute.max(axis=0)) + 0.1
    hv_front = moocore.hypervolume(problem.pareto_front(n_pareto_points=hv_points), ref=ref)
    hv_brute = moocore.hypervolume(brute, ref=ref)
    assert hv_front == pytest.approx(hv_brute, rel=2e-3)


@pytest.mark.parametrize("name", DTLZ)
@pytest.mark.parametrize("n_obj", [4, 5])
def test_many_objective_fronts(name: str, n_obj: int) -> None:
    problem = build(name, n_obj)
    front = problem.pareto_front(n_pareto_points=1500)
    assert front.shape[1] == n_obj and 0.5 * 1500 <= front.shape[0] <= 1500
    assert not dominated_mask(front, front).any()
    assert surface_residual(name, front) < 1e-9
    points = problem.evaluate(optimal_decisions(name, problem, 200, np.random.default_rng(3)))
    assert surface_residual(name, points) < 1e-9
    assert not dominated_mask(points, front, margin=1e-7).any()


# --------------------------------------------------------------------------------------------
# hypervolume at reference point 1.1


def _hv_dtlz5_3obj() -> float:
    # y is dominated by the curve (c cos t, c cos t, sin t), c = 1/sqrt(2), iff
    # 2 min(y1, y2)^2 + y3^2 >= 1; the rest of [0, 1.1]^3 has volume
    # int_0^1 (2.2 s - s^2) dy3 with s = sqrt((1 - y3^2) / 2).
    return 1.1**3 - (1.1 * math.pi / (2.0 * math.sqrt(2.0)) - 1.0 / 3.0)


HV_CASES = [
    # (name, n_obj, exact hypervolume of the true front, allowed shortfall of the sample)
    ("zdt1", 2, 0.1 + 2.0 / 3.0 + 0.11, 1e-3),
    ("zdt2", 2, 0.1 + 1.0 / 3.0 + 0.11, 1e-3),
    ("zdt4", 2, 0.1 + 2.0 / 3.0 + 0.11, 1e-3),
    ("zdt6", 2, 0.1 * (1 - ZDT6_F1_MIN) + (1 - ZDT6_F1_MIN**3) / 3.0 + 0.11, 1e-3),
    ("dtlz1", 2, 1.1**2 - 0.5**2 / 2.0, 1e-3),
    ("dtlz1", 3, 1.1**3 - 1.0 / 48.0, 2e-3),
    ("dtlz2", 2, 1.1**2 - math.pi / 4.0, 1e-3),
    # 4950 Das-Dennis points on the sphere: the staircase misses O(spacing) ~ 0.008
    ("dtlz2", 3, 1.1**3 - math.pi / 6.0, 1.2e-2),
    ("dtlz3", 3, 1.1**3 - math.pi / 6.0, 1.2e-2),
    ("dtlz4", 3, 1.1**3 - math.pi / 6.0, 1.2e-2),
    ("dtlz5", 2, 1.1**2 - math.pi / 4.0, 1e-3),
    ("dtlz5", 3, _hv_dtlz5_3obj(), 1e-3),
    ("dtlz6", 3, _hv_dtlz5_3obj(), 1e-3),
]


@pytest.mark.parametrize(
    ("name", "n_obj", "exact", "tol"), HV_CASES, ids=[f"{c[0]}-{c[1]}obj" for c in HV_CASES]
)
def test_hypervolume_matches_known_value(name: str, n_obj: int, exact: float, tol: float) -> None:
    front = build(name, n_obj).pareto_front()
    hv = moocore.hypervolume(front, ref=[1.1] * n_obj)
    # a finite subset of the true front can only fall short of the true hypervolume
    assert exact - tol <= hv <= exact + 1e-9


@pytest.mark.parametrize(("name", "n_obj"), [("zdt1", 2), ("dtlz2", 3), ("dtlz1", 3)])
def test_hypervolume_converges_with_front_size(name: str, n_obj: int) -> None:
    exact = {
        "zdt1": 0.1 + 2.0 / 3.0 + 0.11,
        "dtlz2": 1.1**3 - math.pi / 6.0,
        "dtlz1": 1.1**3 - 1.0 / 48.0,
    }[name]
    problem = build(name, n_obj)
    gaps = [
        exact - moocore.hypervolume(problem.pareto_front(n_pareto_points=n), ref=[1.1] * n_obj)
        for n in (500, 5000, 20_000)
    ]
    assert 0.0 < gaps[2] < 0.6 * gaps[1] < 0.6 * gaps[0]


# --------------------------------------------------------------------------------------------
# no network


class NetworkAttempt(Exception):
    pass


@pytest.fixture
def no_network(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    attempts: list[str] = []

    def refuse(what: str) -> Callable[..., Any]:
        def blocked(*args: Any, **kwargs: Any) -> Any:
            attempts.append(f"{what}{args!r}")
            raise NetworkAttempt(what)

        return blocked

    monkeypatch.setattr(socket.socket, "connect", refuse("socket.connect"))
    monkeypatch.setattr(socket.socket, "connect_ex", refuse("socket.connect_ex"))
    monkeypatch.setattr(socket, "create_connection", refuse("socket.create_connection"))
    monkeypatch.setattr(urllib.request, "urlopen", refuse("urlopen"))
    monkeypatch.setattr(urllib.request, "urlretrieve", refuse("urlretrieve"))
    return attempts


def test_network_guard_is_effective(no_network: list[str]) -> None:
    with socket.socket() as s, pytest.raises(NetworkAttempt):
        s.connect(("127.0.0.1", 9))
    with pytest.raises(NetworkAttempt):
        urllib.request.urlopen("http://example.invalid/")
    assert len(no_network) == 2


def test_every_front_is_computed_without_network(no_network: list[str]) -> None:
    for name in ZDT + DTLZ:
        for n_obj in [2] if name in ZDT else [2, 3, 4, 5]:
            problem = build(name, n_obj)
            front = problem.pareto_front(use_cache=False)
            assert front.shape[1] == n_obj and len(front) > 0
            assert np.all(np.isfinite(problem.nadir_point()))
            assert np.all(np.isfinite(problem.ideal_point()))
            assert len(problem.pareto_front(n_pareto_points=20)) > 0
    assert no_network == []


# --------------------------------------------------------------------------------------------
# bad options


BAD_OPTIONS = [
    ("zdt1", {"n_var": 1}, "n_var"),
    ("zdt2", {"n_var": 0}, "n_var"),
    ("zdt3", {"n_var": -4}, "n_var"),
    ("zdt4", {"n_var": 2.5}, "n_var"),
    ("zdt6", {"n_var": "10"}, "n_var"),
    ("zdt1", {"n_var": True}, "n_var"),
    ("zdt1", {"n_var": 10**9}, "n_var"),
    ("dtlz1", {"n_obj": 1}, "n_obj"),
    ("dtlz2", {"n_obj": 1000}, "n_obj"),
    ("dtlz3", {"n_obj": 3.0}, "n_obj"),
    ("dtlz4", {"n_obj": 3, "n_var": 2}, "n_var"),
    ("dtlz5", {"n_obj": 6, "n_var": 5}, "n_var"),
    ("dtlz6", {"n_var": 0}, "n_var"),
    ("dtlz7", {"n_var": 12.0}, "n_var"),
]


@pytest.mark.parametrize(("name", "options", "option"), BAD_OPTIONS)
def test_bad_options_raise_value_error_naming_the_option(
    name: str, options: dict[str, Any], option: str
) -> None:
    factory = ENTRIES[name][0]
    with pytest.raises(ValueError, match=option) as info:
        factory(**options)
    message = str(info.value)
    assert repr(options[option]) in message
    assert re.search(r"\[\w+, \d+\]", message), message  # the allowed range


@pytest.mark.parametrize("bad", [0, -5, 2.5, "100"])
@pytest.mark.parametrize("name", ["zdt1", "zdt3", "dtlz2", "dtlz5", "dtlz7"])
def test_bad_front_size_raises_value_error(name: str, bad: Any) -> None:
    with pytest.raises(ValueError, match="n_pareto_points"):
        build(name, 3).pareto_front(n_pareto_points=bad)


def test_edge_options_are_accepted_and_factories_take_keywords_only() -> None:
    assert build("zdt1", n_var=2).n_var == 2
    smallest = build("dtlz2", 2, n_var=2)
    assert (smallest.n_obj, smallest.n_var) == (2, 2)
    with pytest.raises(TypeError):
        ENTRIES["zdt1"][0](30)
    with pytest.raises(TypeError):
        ENTRIES["dtlz1"][0](n_objectives=3)
