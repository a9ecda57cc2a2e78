"""The run's archive after the harness was made cheaper: bit-identical to the old one.

``OldArchivingProblem`` is the wrapper as it was before (a second pass of pymoo's
``Problem.evaluate`` around the inner one, and every batch merged with the whole archive by
one ``is_nondominated``); it stays here as the slow reference.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from moocore import is_nondominated
from pymoo.core.problem import Problem
from pymoo.optimize import minimize

import algorithms
import problems
from benchmark.experiments import archiving
from benchmark.experiments.archiving import ArchivingProblem
from benchmark.experiments.runner import checkpoint_schedule


class OldArchivingProblem(Problem):
    """The archive wrapper before the harness was cut (reference for equality)."""

    def __init__(self, inner: Problem, checkpoints: np.ndarray) -> None:
        super().__init__(
            n_var=inner.n_var,
            n_obj=inner.n_obj,
            n_ieq_constr=inner.n_ieq_constr,
            xl=inner.xl,
            xu=inner.xu,
        )
        self.inner = inner
        self.checkpoints = np.asarray(checkpoints, dtype=np.int64)
        self.n_eval = 0
        self.n_feasible = 0
        self.X = np.empty((0, inner.n_var))
        self.F = np.empty((0, inner.n_obj))
        self.G = np.empty((0, inner.n_ieq_constr))
        self.snapshots: list[tuple[int, np.ndarray]] = []
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._next = 0

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        res = self.inner.evaluate(x, return_as_dictionary=True)
        f = np.asarray(res["F"], dtype=float)
        out["F"] = f
        g = np.asarray(res["G"], dtype=float) if self.n_ieq_constr else np.zeros((len(x), 0))
        if self.n_ieq_constr:
            out["G"] = g
        self.n_eval += len(x)
        self.last = (np.array(x, dtype=float), f.copy(), g.copy())
        feasible = (g <= 0).all(axis=1)
        self.n_feasible += int(feasible.sum())
        if feasible.any():
            xs = np.vstack([self.X, x[feasible]])
            fs = np.vstack([self.F, f[feasible]])
            gs = np.vstack([self.G, g[feasible]])
            keep = is_nondominated(fs)
            self.X, self.F, self.G = xs[keep], fs[keep], gs[keep]
        while self._next < len(self.checkpoints) and self.n_eval >= self.checkpoints[self._next]:
            self.snapshots.append((self.n_eval, self.F.copy()))
            self._next += 1


class Replay(Problem):
    """Answers each ``evaluate`` with the next prepared (F, G) batch (its first len(X) rows),
    whatever X is."""

    def __init__(self, batches: list[tuple[np.ndarray, np.ndarray]], n_var: int) -> None:
        n_obj, n_ieq = batches[0][0].shape[1], batches[0][1].shape[1]
        super().__init__(n_var=n_var, n_obj=n_obj, n_ieq_constr=n_ieq, xl=0.0, xu=1.0)
        self.queue = list(batches)

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        f, g = self.queue.pop(0)
        out["F"] = f[: len(x)]
        if self.n_ieq_constr:
            out["G"] = g[: len(x)]


def random_batches(
    rng: np.random.Generator, n_obj: int, n_ieq: int, *, nan: bool
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Batches on a coarse grid (ties and exact duplicates within and across batches),
    some rows infeasible, some batches all infeasible, optionally NaN and inf objectives."""
    out: list[tuple[np.ndarray, np.ndarray]] = []
    seen = np.empty((0, n_obj))
    for i in range(40):
        n = int(rng.integers(1, 30))
        f = rng.integers(0, 7, size=(n, n_obj)).astype(float)
        if len(seen) and i % 3:
            rows = rng.integers(0, len(seen), size=max(1, n // 3))
            f[: len(rows)] = seen[rows][:n]  # points met before
        f[rng.random(n) < 0.2] = f[0]  # duplicates inside the batch
        if nan and i in (25, 31):
            f[rng.integers(0, n)] = np.nan
        if i == 12:
            f[0, 0] = np.inf
        g = rng.normal(size=(n, n_ieq)) - 0.7
        if n_ieq and i == 5:
            g[:] = 1.0  # nothing feasible
        out.append((f, g))
        seen = np.vstack([seen, f])
    return out


def assert_same(new: ArchivingProblem, old: OldArchivingProblem) -> None:
    for a, b in ((new.X, old.X), (new.F, old.F), (new.G, old.G)):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)  # content and row order; NaN == NaN here
    assert (new.n_eval, new.n_feasible) == (old.n_eval, old.n_feasible)
    assert [n for n, _ in new.snapshots] == [n for n, _ in old.snapshots]
    for (_, a), (_, b) in zip(new.snapshots, old.snapshots, strict=True):
        np.testing.assert_array_equal(a, b)
    assert new.last is not None and old.last is not None
    for a, b in zip(new.last, old.last, strict=True):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize(("n_obj", "n_ieq"), [(2, 0), (2, 2), (3, 1), (4, 3)])
@pytest.mark.parametrize("read", ["after every batch", "at the end", "at the end, short queue"])
def test_random_batches_give_the_old_archive_exactly(
    seed: int, n_obj: int, n_ieq: int, read: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Reading the archive brings it up to date, so reading it only at the end (and at the
    snapshots) lets queued batches be merged together, several times with a short queue."""
    if read.endswith("short queue"):
        monkeypatch.setattr(archiving, "_PENDING_ROWS", 7)
    rng = np.random.default_rng(1000 * seed + 10 * n_obj + n_ieq)
    batches = random_batches(rng, n_obj, n_ieq, nan=seed % 2 == 1)
    n_var = 3
    xs = [rng.random((len(f), n_var)) for f, _ in batches]
    checkpoints = np.cumsum([len(f) for f, _ in batches])[::4]
    new = ArchivingProblem(Replay(batches, n_var), checkpoints)
    old = OldArchivingProblem(Replay(batches, n_var), checkpoints)
    asked = ["F", "G", "H"]  # what pymoo's Evaluator asks for
    for x in xs:
        got = new.evaluate(x, return_values_of=asked, return_as_dictionary=True)
        want = old.evaluate(x, return_values_of=asked, return_as_dictionary=True)
        assert set(got) == set(want)
        for name in want:
            assert got[name].shape == want[name].shape and got[name].dtype == want[name].dtype
            np.testing.assert_array_equal(got[name], want[name])
        if read == "after every batch":
            assert_same(new, old)
    assert_same(new, old)
    assert len(new.batches) == len(new.harness) == len(batches)
    assert all(h > 0 for h in new.harness) and new.harness_seconds > 0


def test_every_way_of_calling_evaluate_answers_as_pymoo_does() -> None:
    f = np.array([[1.0, 2.0], [2.0, 1.0], [3.0, 3.0]])
    g = np.array([[-1.0], [0.5], [-0.1]])
    calls: list[dict[str, Any]] = [
        {},
        {"return_as_dictionary": True},
        {"return_values_of": ["F"]},
        {"return_values_of": ["G", "F"]},
        {"return_values_of": ["F", "G", "H"]},
    ]
    for kwargs in calls:
        x = np.full((3, 2), 0.5)
        new = ArchivingProblem(Replay([(f, g)] * 2, 2), np.array([3]))
        old = OldArchivingProblem(Replay([(f, g)] * 2, 2), np.array([3]))
        for arg in (x, x[0]):  # one decision vector takes pymoo's general path
            got, want = _values(new.evaluate(arg, **kwargs)), _values(old.evaluate(arg, **kwargs))
            assert [k for k, _ in got] == [k for k, _ in want]
            for (_, a), (_, b) in zip(got, want, strict=True):
                assert a.shape == b.shape and a.dtype == b.dtype
                np.testing.assert_array_equal(a, b)
        assert len(new.harness) == len(new.batches) == 2


def _values(answer: Any) -> list[tuple[Any, np.ndarray]]:
    """An ``evaluate`` answer (one array, a tuple or a dictionary) as (name or place, array)."""
    if isinstance(answer, dict):
        return sorted(answer.items())
    if isinstance(answer, tuple):
        return list(enumerate(answer))
    return [(0, answer)]


def _run(wrapper: type, problem: str, algorithm: str, budget: int, pop: int) -> Any:
    inner = problems.get_problem(problem)
    wrapped = wrapper(inner, checkpoint_schedule(pop, budget, 20))
    res = minimize(wrapped, algorithms.create(algorithm, pop_size=pop), ("n_eval", budget), seed=3)
    return wrapped, res


@pytest.mark.parametrize(
    ("problem", "algorithm"), [("zdt1", "nsga2"), ("dtlz2", "mopso"), ("paper", "nsga2")]
)
def test_whole_runs_are_bit_identical_to_the_old_harness(problem: str, algorithm: str) -> None:
    new, res_new = _run(ArchivingProblem, problem, algorithm, 2000, 40)
    old, res_old = _run(OldArchivingProblem, problem, algorithm, 2000, 40)
    assert_same(new, old)
    assert len(new.F) > 1
    np.testing.assert_array_equal(res_new.F, res_old.F)
