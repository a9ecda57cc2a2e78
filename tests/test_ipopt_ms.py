"""The gradient baseline ``ipopt-ms`` (algorithms.gradient) and the CasADi graph seam.

The optimiser contract kit (``algorithms.testing``) runs on pymoo's ZDT/TNK/DTLZ problems,
which offer no CasADi graph, and counts points rather than evaluation equivalents, so the
same properties are checked here on ``paper`` (CasADi's VM for speed: no compilation):
bounds, exact budget in evaluation equivalents, same seed same run (also in a fresh
process), another seed another run, a picklable fresh algorithm, a feasible non-dominated
``opt``. The compiled Jacobian against the VM's is a slow test (its first compile takes ~30 s).
"""

from __future__ import annotations

import hashlib
import json
import pickle
import subprocess
import sys

import numpy as np
import pytest
from moocore import is_nondominated
from pymoo.optimize import minimize

import algorithms
import problems
from benchmark import ConfigError, Experiment
from benchmark.cli import main
from benchmark.experiments.runner import ArchivingProblem, checkpoint_schedule, run_algorithm


@pytest.fixture(scope="module")
def paper() -> problems.Problem:
    return problems.get_problem("paper", backend="vm", threads=1)


def _finite_point(problem, rng: np.random.Generator) -> np.ndarray:
    graph = problem.casadi_function()
    while True:
        x = problem.xl + rng.random(problem.n_var) * (problem.xu - problem.xl)
        f, g = (np.array(v, dtype=float).ravel() for v in graph(x))
        if np.isfinite(f).all() and np.isfinite(g).all() and g[0] < -1e-3:
            return x


def test_graph_is_the_evaluators_function(paper) -> None:
    """casadi_function gives the F, G that evaluate gives (same operations, VM)."""
    rng = np.random.default_rng(0)
    x = np.stack([_finite_point(paper, rng) for _ in range(3)])
    f, g = paper.evaluate(x, return_values_of=["F", "G"])
    graph = paper.casadi_function()
    for i in range(3):
        fi, gi = (np.array(v, dtype=float).ravel() for v in graph(x[i]))
        np.testing.assert_array_equal(fi, f[i])
        np.testing.assert_array_equal(gi, g[i])


def test_jacobian_matches_central_differences_on_paper(paper) -> None:
    """d[F; G]/dx from the graph (reverse mode) against central differences of the graph,
    at points with clearance (away from the collision step), entry by entry relative to the
    row's largest entry."""
    rng = np.random.default_rng(4)
    graph, jacobian = paper.casadi_function(), paper.casadi_jacobian()

    def fg(x: np.ndarray) -> np.ndarray:
        return np.concatenate([np.array(v, dtype=float).ravel() for v in graph(x)])

    checked = 0
    for _ in range(3):
        x = _finite_point(paper, rng)
        jac = np.array(jacobian(x), dtype=float)
        assert jac.shape == (paper.n_obj + paper.n_ieq_constr, paper.n_var)
        fd = np.empty_like(jac)
        for j in range(paper.n_var):
            h = 1e-6 * max(1.0, abs(x[j]))
            e = np.zeros_like(x)
            e[j] = h
            fd[:, j] = (fg(x + e) - fg(x - e)) / (2 * h)
        # every row, kinks included: g2 (a clamped max) is 0 with a zero gradient on both
        # sides where no limit is crossed, and a random point is almost surely off a kink
        scale = np.maximum(np.abs(fd).max(axis=1, keepdims=True), 1e-12)
        np.testing.assert_allclose(jac / scale, fd / scale, atol=1e-4)
        checked += 1
    assert checked == 3


def _run(problem, budget: int, seed: int, **options):
    algorithm = algorithms.create("ipopt-ms", pop_size=4, max_iter=15, **options)
    checkpoints = checkpoint_schedule(4, budget, 5)
    return run_algorithm(problem, algorithm, budget, seed, checkpoints)


def _digest(wrapped: ArchivingProblem) -> str:
    return hashlib.sha256(wrapped.X.tobytes() + wrapped.F.tobytes()).hexdigest()


@pytest.mark.parametrize("tuned", [True, False])
def test_budget_is_exact_and_every_count_agrees(paper, monkeypatch, tuned: bool) -> None:
    """Jacobians are charged jacobian_cost each; the termination's count, the archive's
    n_eval, the batch log and the snapshots agree, the budget is never exceeded and the log's
    `entered` indices point at real evaluations, never at a charge."""
    charges: list[tuple[int, int]] = []  # (first index charged, count)
    original = ArchivingProblem.charge_evaluations

    def spy(self, n, seconds):
        charges.append((self.n_eval + 1, n))
        return original(self, n, seconds)

    monkeypatch.setattr(ArchivingProblem, "charge_evaluations", spy)
    budget = 433  # the last few evaluations cannot pay a Jacobian
    before = paper.n_evaluated
    wrapped, res = _run(paper, budget, 3, tuned=tuned)
    alg = res.algorithm
    assert alg.evaluator.n_eval == wrapped.n_eval == budget
    rows = np.array([b[2] for b in wrapped.batches])
    assert rows.sum() == budget
    assert wrapped.snapshots[-1][0] == budget
    charged = {i for first, n in charges for i in range(first, first + n)}
    assert charges and all(n == alg.jacobian_cost == 16 for _, n in charges)
    assert len(charged) + paper.n_evaluated - before == budget
    entered = np.asarray(wrapped.log.entered)
    assert len(entered) and not set(entered.tolist()) & charged
    assert entered.max() <= budget
    solves = alg.solves
    assert solves and sum(s["jacobians"] for s in solves) == len(charges)
    # what the run evaluated lies in the box, and opt is its feasible non-dominated set
    x, g = wrapped.log.X, wrapped.log.G
    assert ((x >= paper.xl) & (x <= paper.xu)).all()
    assert (g <= 0).all()
    opt_f = res.opt.get("F")
    assert len(opt_f) and is_nondominated(opt_f).all()
    assert (res.opt.get("G") <= 0).all()


def test_same_seed_same_run_other_seed_other_run_and_pickling(paper) -> None:
    first, _ = _run(paper, 300, 5)
    again, _ = _run(paper, 300, 5)
    other, _ = _run(paper, 300, 6)
    assert _digest(first) == _digest(again) != _digest(other)
    fresh = algorithms.create("ipopt-ms", pop_size=4, max_iter=15)
    copy = pickle.loads(pickle.dumps(fresh))
    res = minimize(paper, copy, ("n_eval", 300), seed=5)
    assert res.algorithm.evaluator.n_eval == 300


_CHILD = """
import hashlib, json, sys
import algorithms, problems
from benchmark.experiments.runner import checkpoint_schedule, run_algorithm
paper = problems.get_problem("paper", backend="vm", threads=1)
alg = algorithms.create("ipopt-ms", pop_size=4, max_iter=15)
wrapped, _ = run_algorithm(paper, alg, 300, 5, checkpoint_schedule(4, 300, 5))
print(json.dumps(hashlib.sha256(wrapped.X.tobytes() + wrapped.F.tobytes()).hexdigest()))
"""


def test_same_seed_same_run_in_a_fresh_process(paper) -> None:
    here, _ = _run(paper, 300, 5)
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], capture_output=True, text=True, check=True, timeout=300
    )
    assert json.loads(out.stdout.strip().splitlines()[-1]) == _digest(here)


def test_a_problem_without_a_graph_is_refused(tmp_path, capsys) -> None:
    """`bench run` exits 2 naming the problem and the problems that qualify; the Python API
    raises the same message; the algorithm itself refuses in set-up."""
    args = ["run", "--algo", "ipopt-ms", "--problem", "zdt1", "--seeds", "1"]
    assert main([*args, "--budget", "500", "--out", str(tmp_path)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "algorithm 'ipopt-ms' cannot run on problem 'zdt1'" in line
    assert "problems that qualify: paper," in line and "zdt" not in line.split("qualify")[1]
    with pytest.raises(ConfigError) as api:
        Experiment(out=tmp_path, problems=["zdt1"], algorithms=["ipopt-ms"]).validate()
    assert str(api.value) == line.removeprefix("bench: error: ")
    with pytest.raises(ValueError, match="problem ZDT1 offers no CasADi graph"):
        minimize(problems.get_problem("zdt1"), algorithms.create("ipopt-ms"), ("n_eval", 50))
    assert "graph" in problems.describe("paper").tags
    assert "graph" not in problems.describe("zdt1").tags


def test_bad_options_name_the_value() -> None:
    with pytest.raises(
        ValueError,
        match=r"jacobian_cost=0 is out of range; it must be an integer >= 1; function-eval",
    ):
        algorithms.create("ipopt-ms", jacobian_cost=0)
    with pytest.raises(
        ValueError, match=r"max_iter=-1 is out of range; it must be an integer >= 1"
    ):
        algorithms.create("ipopt-ms", max_iter=-1)


def test_the_archiving_wrapper_forwards_the_graph_only_when_there_is_one(paper) -> None:
    wrapped = ArchivingProblem(paper, np.array([10]))
    assert wrapped.casadi_function == paper.casadi_function
    assert wrapped.casadi_jacobian == paper.casadi_jacobian
    plain = ArchivingProblem(problems.get_problem("zdt1"), np.array([10]))
    assert getattr(plain, "casadi_function", None) is None
    with pytest.raises(
        ValueError, match=r"n=0 is out of range; it must be an integer >= 1; a count of evaluation"
    ):
        wrapped.charge_evaluations(0, 0.0)
    wrapped.charge_evaluations(12, 0.5)
    assert wrapped.n_eval == 12 and wrapped.batches[-1][1:] == (0.5, 12)
    assert wrapped.snapshots and wrapped.snapshots[0][0] == 12  # the checkpoint at 10


def test_the_jacobian_falls_back_to_the_vm_without_a_compiler(tmp_path, monkeypatch) -> None:
    from problems.planning import toolchain

    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setattr(toolchain, "_WARNED", set())
    problem = problems.get_problem("paper", cache_dir=tmp_path, threads=1)
    with pytest.warns(RuntimeWarning, match=r"evaluating the Jacobian with CasADi's virtual"):
        jacobian = problem.casadi_jacobian()
    x = _finite_point(problem, np.random.default_rng(1))
    reference = problems.get_problem("paper", backend="vm").casadi_jacobian()
    np.testing.assert_array_equal(np.array(jacobian(x)), np.array(reference(x)))
    assert not list(tmp_path.glob("*.so"))


@pytest.mark.slow
def test_compiled_jacobian_equals_the_vms() -> None:
    compiled = problems.get_problem("paper", backend="compiled")
    vm = problems.get_problem("paper", backend="vm")
    rng = np.random.default_rng(2)
    for _ in range(5):
        x = _finite_point(vm, rng)
        a = np.array(compiled.casadi_jacobian()(x), dtype=float)
        b = np.array(vm.casadi_jacobian()(x), dtype=float)
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12 * np.abs(b).max())


# --- measurements for docs/gradient.md: python -m tests.test_ipopt_ms cost | starts BUDGET SEEDS


def _per_point(fn, X: np.ndarray, reps: int = 3) -> float:
    """Best over ``reps`` of the mean seconds of ``fn(x)`` over the rows of ``X``."""
    import time

    best = np.inf
    for _ in range(reps):
        start = time.perf_counter()
        for x in X:
            fn(x)
        best = min(best, (time.perf_counter() - start) / len(X))
    return best


def measure_cost() -> None:
    """The Jacobian's cost in F, G evaluations on paper (compiled and VM), printed."""
    rng = np.random.default_rng(0)
    comp = problems.get_problem("paper", threads=1)
    scalar = problems.get_problem("paper", threads=1, lanes=1)
    vm = problems.get_problem("paper", backend="vm", threads=1)
    X = comp.xl + rng.random((300, comp.n_var)) * (comp.xu - comp.xl)
    p = scalar.scene_values
    base = scalar.evaluator.shared._base  # the scalar C library, called like the Jacobian's
    jac = comp._built_jacobian()
    t_j = _per_point(lambda x: jac(np.r_[x, p]), X)
    t_f = _per_point(lambda x: base(np.r_[x, p]), X)
    t_f1 = _per_point(lambda x: scalar.evaluator.evaluate(x[None]), X)
    t_s1 = _per_point(lambda x: comp.evaluator.evaluate(x[None]), X)
    t_batch = _per_point(lambda _: comp.evaluator.evaluate(X), X[:10]) / len(X)
    t_jv = _per_point(vm.casadi_jacobian(), X[:50], 1)
    t_fv = _per_point(vm.casadi_function(), X[:50], 1)
    path = comp.evaluator.path
    print(f"compiled Jacobian {t_j * 1e3:.3f} ms/point")
    print(f"compiled scalar F,G (one CasADi call) {t_f * 1e3:.3f} ms: ratio {t_j / t_f:.1f}")
    print(f"scalar F,G via the evaluator, one point {t_f1 * 1e3:.3f} ms: ratio {t_j / t_f1:.1f}")
    print(f"{path} F,G via the evaluator, one point {t_s1 * 1e3:.3f} ms: ratio {t_j / t_s1:.1f}")
    print(f"{path} F,G in a batch of {len(X)} {t_batch * 1e3:.4f} ms: ratio {t_j / t_batch:.0f}")
    print(f"VM Jacobian {t_jv * 1e3:.2f} ms, F,G {t_fv * 1e3:.2f} ms: ratio {t_jv / t_fv:.1f}")
    J = np.stack([np.array(jac(np.r_[x, p])) for x in X])
    bad = int((~np.isfinite(J).all(axis=(1, 2))).sum())
    print(f"non-finite Jacobians at {bad} of {len(X)} uniform points")


def measure_starts(budget: int, seeds: int) -> None:
    """Per-start outcomes of ipopt-ms (defaults and tuned) on paper, seeds 0..seeds-1."""
    import collections
    import time

    paper = problems.get_problem("paper")
    for tuned in (False, True):
        status: collections.Counter[str] = collections.Counter()
        n = start_ok = end_ok = 0
        fronts, seconds = [], []
        for seed in range(seeds):
            alg = algorithms.create("ipopt-ms", tuned=tuned)
            began = time.perf_counter()
            wrapped, res = run_algorithm(
                paper, alg, budget, seed, checkpoint_schedule(20, budget, 5)
            )
            seconds.append(round(time.perf_counter() - began, 1))
            for s in res.algorithm.solves:
                if s["status"] == "budget":  # cut by the budget: not an outcome
                    continue
                n += 1
                status[s["status"]] += 1
                start_ok += s["start_feasible"]
                end_ok += bool(s["end_feasible"])
            fronts.append(len(wrapped.F))
        print(
            f"tuned={tuned}: {n} finished solves, start feasible {start_ok / n:.1%}, end "
            f"feasible {end_ok / n:.1%}, statuses {dict(status)}, fronts {fronts}, s {seconds}"
        )


if __name__ == "__main__":
    if sys.argv[1:2] == ["cost"]:
        measure_cost()
    elif sys.argv[1:2] == ["starts"] and len(sys.argv) == 4:
        measure_starts(int(sys.argv[2]), int(sys.argv[3]))
    else:
        raise SystemExit("usage: python -m tests.test_ipopt_ms cost | starts BUDGET SEEDS")


def test_a_run_records_what_its_solves_did(tmp_path) -> None:
    """``details.report``: the solves' outcomes, counted from the algorithm's own records."""
    from benchmark import Experiment
    from benchmark.experiments.cells import plan
    from benchmark.experiments.runner import execute

    exp = Experiment(
        name="r",
        out=tmp_path,
        # the VM's Jacobian: compiling it would add ~30 s to the default run on a clean cache
        problems=[{"name": "paper", "options": {"backend": "vm"}}],
        algorithms=[{"name": "ipopt-ms", "options": {"max_iter": 15}}],
        seeds=1,
        budget=150,
        pop=4,
    )
    cell = plan(exp)[0]
    result = execute(cell.key, cell.config, keep_algorithm=True)
    assert result.status == "ok", result.error
    report, solves = result.details["report"], result.algorithm.solves
    assert report["solves"] == len(solves) > 0
    assert sum(report["status"].values()) == len(solves)
    assert report["status"] == {s: [r["status"] for r in solves].count(s) for s in report["status"]}
    assert report["end_feasible"] == sum(bool(r["end_feasible"]) for r in solves)
    assert 0 <= report["start_feasible"] <= len(solves)
    json.dumps(report)  # storable as the record's JSON
    nsga2 = Experiment(
        name="n", out=tmp_path, problems=["zdt1"], algorithms=["nsga2"], seeds=1, budget=40, pop=20
    )
    other = plan(nsga2)[0]
    assert execute(other.key, other.config).details["report"] is None
