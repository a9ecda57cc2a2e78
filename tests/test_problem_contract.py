"""One contract, every registered problem: the kit plug-ins use (``problems.testing``) applied
to each entry, plus proof that the kit fails broken problems."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest
from pymoo.core.problem import Problem

import problems
from problems.families import SUITE_FILES
from problems.testing import check_entry, check_problem

#: cheaper settings for entries that have the option (the trajectory problems: a 40-step
#: grid compiles in about a second per variant instead of the default grid's minutes)
FAST_OPTIONS: dict[str, Any] = {"n_steps": 40}


#: the frozen suites' entries have no default instance (a label names it): check one
REQUIRED_OPTIONS: dict[str, dict[str, Any]] = {
    suite: {"instance": "paper/sphere/easy/0"} for suite in SUITE_FILES
}


def fast_options(name: str) -> dict[str, Any]:
    declared = problems.describe(name).options
    fast = {k: v for k, v in FAST_OPTIONS.items() if k in declared}
    return fast | REQUIRED_OPTIONS.get(name, {})


@pytest.mark.parametrize("name", problems.names())
def test_entry_meets_the_contract(name: str) -> None:
    check_entry(name, options=fast_options(name))


def test_the_robot_entries_are_checked_on_the_short_grid() -> None:
    robots = [n for n in problems.names() if "robot" in problems.describe(n).tags]
    assert {"paper", "paper-tight"} <= set(robots)
    # a frozen suite's instances fix their grid: only their instance is chosen
    frozen = [n for n in robots if n in SUITE_FILES]
    assert frozen and all(fast_options(n) == REQUIRED_OPTIONS[n] for n in frozen)
    assert all(fast_options(n) == {"n_steps": 40} for n in robots if n not in frozen)


def test_unknown_names_are_rejected_with_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown problem 'zdt5'\. Did you mean .*zdt"):
        check_entry("zdt5")


# --------------------------------------------------------------------------------------------
# a sound toy problem and broken variants the kit must catch (module level, so they pickle)


class Toy(Problem):
    """3 variables in [0, 1], 2 objectives, 1 constraint; front ``f2 = scale (1 - f1/scale)``."""

    def __init__(self, scale: float = 1.0) -> None:
        super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)
        self.scale = scale

    def objectives(self, x: np.ndarray) -> np.ndarray:
        return self.scale * np.column_stack([x[:, 0], 1.0 - x[:, 0] + x[:, 1:].sum(axis=1)])

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        out["F"] = self.objectives(x)
        out["G"] = x[:, 1:2] - 0.9

    def _calc_pareto_front(self, *args: Any, **kwargs: Any) -> np.ndarray | None:
        f1 = np.linspace(0.0, 1.0, 11)
        return self.scale * np.column_stack([f1, 1.0 - f1])


class NaNs(Toy):
    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out)
        out["F"][3, 1] = np.nan


class TooWide(Toy):
    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out)
        out["F"] = np.column_stack([out["F"], x[:, 2]])


class Transposed(Toy):
    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out)
        out["F"] = out["F"].T


class NoConstraint(Toy):
    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        out["F"] = self.objectives(x)


class Noisy(Toy):
    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out)
        out["F"] = out["F"] + np.random.default_rng().normal(0.0, 1e-9, out["F"].shape)


class DrawsAtBuild(Toy):
    """Deterministic per instance, but every build draws a new offset."""

    def __init__(self, scale: float = 1.0) -> None:
        super().__init__(scale)
        self.offset = float(np.random.default_rng().uniform())

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out)
        out["F"] = out["F"] + self.offset


class Unpicklable(Toy):
    def __init__(self, scale: float = 1.0) -> None:
        super().__init__(scale)
        self.transform = lambda f: f


class ForgetsOnPickle(Toy):
    def __reduce__(self) -> Any:
        return (type(self), ())  # the unpickled copy has the default scale


class MutatesX(Toy):
    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out)
        x[:, 0] = 0.0


class EmptyBox(Toy):
    def __init__(self, scale: float = 1.0) -> None:
        super().__init__(scale)
        self.xu = self.xl.copy()


class DominatedFront(Toy):
    def _calc_pareto_front(self, *args: Any, **kwargs: Any) -> np.ndarray:
        front = super()._calc_pareto_front()
        assert front is not None
        return np.vstack([front, [[0.9, 0.9]]])


class DownloadedFront(Toy):
    def _calc_pareto_front(self, *args: Any, **kwargs: Any) -> np.ndarray:
        raise OSError("no network: could not download the front file")


class NoFront(Toy):
    def _calc_pareto_front(self, *args: Any, **kwargs: Any) -> None:
        return None


def not_a_problem(scale: float = 1.0) -> str:
    return "zdt1"


def test_the_kit_passes_a_sound_problem() -> None:
    check_problem(Toy, declared_options={"scale": 1.0}, analytic_front=True)
    check_problem(Toy, options={"scale": 2.0}, declared_options={"scale": 1.0})
    check_problem(NoFront)  # no front, none required
    check_problem(DownloadedFront, analytic_front=False)  # not called


@pytest.mark.parametrize(
    ("factory", "kwargs", "message"),
    [
        (NaNs, {}, r"NaNs: evaluate\(X\) returned non-finite F\[3, 1\] = nan"),
        (
            TooWide,
            {},
            r"TooWide: _evaluate sets out\['F'\] of shape \(16, 3\) .* expected \(16, 2\)",
        ),
        (Transposed, {}, r"Transposed: _evaluate sets out\['F'\] of shape \(2, 16\)"),
        (NoConstraint, {}, r"NoConstraint: _evaluate\(X, out\) did not set out\['G'\]"),
        (Noisy, {}, r"Noisy: two evaluations of the same X: F differs on 16 of 16 points"),
        (DrawsAtBuild, {}, r"DrawsAtBuild: a second factory\(\): F differs"),
        (Unpicklable, {}, r"Unpicklable: the built problem does not pickle"),
        (
            functools.partial(ForgetsOnPickle, scale=2.0),
            {},
            r"ForgetsOnPickle\(scale=2\.0\): the unpickled problem: F differs",
        ),
        (MutatesX, {}, r"MutatesX: evaluate\(X\) modified the decision vectors X"),
        (EmptyBox, {}, r"EmptyBox: bound xl\[0\] = 0\.0 is not below xu\[0\] = 0\.0"),
        (
            Toy,
            {"declared_options": {"scale": 3.0}},
            r"Toy: building with the declared defaults spelled out: F differs",
        ),
        (DominatedFront, {}, r"DominatedFront: pareto_front\(\) has 1 of 12 points dominated"),
        (DownloadedFront, {}, r"DownloadedFront: pareto_front\(\) raised OSError: no network"),
        (
            NoFront,
            {"analytic_front": True},
            r"NoFront: analytic_front=True .* but pareto_front\(\) returned None",
        ),
        (not_a_problem, {}, r"not_a_problem: factory\(\) returned str, not a pymoo Problem"),
        (Toy, {"options": {"scal": 1.0}}, r"Toy: factory\(scal=1\.0\) raised TypeError"),
    ],
    ids=lambda v: getattr(v, "__name__", getattr(getattr(v, "func", None), "__name__", None)),
)
def test_the_kit_catches_a_broken_problem(factory: Any, kwargs: Any, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_problem(factory, **kwargs)
