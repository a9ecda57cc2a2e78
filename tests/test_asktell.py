"""The ask/tell seam (algorithms.asktell) and its Optuna and Nevergrad entries: the contract
kit on every entry, the budget, the seed, bad optimiser output (also inside a campaign),
missing libraries, the pitfalls of batched TPE and Nevergrad's reference point, and the
plug-in example of docs/outside.md."""

from __future__ import annotations

import functools
import importlib
import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
from pymoo.optimize import minimize
from pymoo.problems import get_problem

import algorithms
from algorithms.asktell import (
    AskTellAlgorithm,
    OptimizerOutputError,
    OutsideLibraryMissing,
    SearchSpace,
)
from algorithms.testing import check_entry, check_reproducible_in_fresh_process

optuna = pytest.importorskip("optuna")
nevergrad = pytest.importorskip("nevergrad")

ROOT = Path(__file__).resolve().parents[1]
ENTRIES = ["optuna-nsga2", "optuna-tpe", "ng-de", "ng-ngopt"]
#: small runs: TPE's cost per trial grows with the trials, so it gets the smallest
SMALL = {"optuna-tpe": (63, 10)}
DEFAULT_SMALL = (125, 20)


# --- a scripted ask/tell optimiser ---------------------------------------------------------


class Scripted:
    """Uniform points from space.seed; ``fault`` makes ask return a bad array instead."""

    spaces: ClassVar[list[SearchSpace]] = []
    told: ClassVar[list[int]] = []

    def __init__(self, space: SearchSpace, fault: str = "") -> None:
        Scripted.spaces.append(space)
        self.space, self.fault = space, fault
        self.rng = np.random.default_rng(space.seed)

    def ask(self, n: int) -> Any:
        s = self.space
        x = self.rng.uniform(s.xl, s.xu, (n, s.n_var))
        if self.fault == "nan":
            x[n - 1, 1] = np.nan
        elif self.fault == "outside":
            x[0, 2] = s.xu[2] + 0.5
        elif self.fault == "shape":
            x = x[:, :-1]
        elif self.fault == "slack":  # float noise at a bound: clipped, not an error
            x[0, 0] = s.xu[0] + 1e-15
        return x

    def tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        Scripted.told.append(len(x))


def scripted(pop_size: int = 20, fault: str = "") -> AskTellAlgorithm:
    return AskTellAlgorithm(
        functools.partial(Scripted, fault=fault), pop_size=pop_size, name="scripted"
    )


# --- the seam --------------------------------------------------------------------------------


def test_the_budget_is_used_exactly_and_never_exceeded() -> None:
    Scripted.told.clear()
    res = minimize(get_problem("zdt1"), scripted(pop_size=20), ("n_eval", 205), seed=1)
    assert res.algorithm.evaluator.n_eval == 205
    assert Scripted.told == [20] * 10 + [5]  # the last ask is what the budget has left
    assert len(res.pop) == 5  # res.pop is the last batch


def test_the_run_seed_reaches_the_optimiser_and_the_front_is_the_archive() -> None:
    Scripted.spaces.clear()
    problem = get_problem("tnk")
    runs = [minimize(problem, scripted(), ("n_eval", 100), seed=s) for s in (4, 4, 5)]
    seeds = [space.seed for space in Scripted.spaces]
    assert seeds[0] == seeds[1] != seeds[2]
    space = Scripted.spaces[0]
    assert (space.n_obj, space.n_ieq, space.batch, space.budget) == (2, 2, 20, 100)
    assert np.array_equal(runs[0].F, runs[1].F)
    # the front is feasible (the contract kit below checks it is the archive's)
    res = runs[0]
    assert res.G is not None and (res.G <= 0).all()


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        ("nan", r"'scripted': ask\(20\) returned x\[19, 1\] = nan; every value must be finite"),
        ("outside", r"'scripted': ask\(20\) returned x\[0, 2\] = 1\.5\d* outside its bounds \[0\.0, 1\.0\]"),
        ("shape", r"'scripted': ask\(20\) returned an array of shape \(20, 29\); it must be \(20, 30\)"),
    ],
)  # fmt: skip
def test_bad_optimiser_output_names_the_optimiser_and_the_value(fault: str, message: str) -> None:
    with pytest.raises(OptimizerOutputError, match=message):
        minimize(get_problem("zdt1"), scripted(fault=fault), ("n_eval", 100), seed=1)


def test_float_noise_at_a_bound_is_clipped_onto_it() -> None:
    res = minimize(get_problem("zdt1"), scripted(fault="slack"), ("n_eval", 40), seed=1)
    assert res.algorithm.evaluator.n_eval == 40  # no error; X of every batch within [0, 1]
    assert (res.pop.get("X") <= 1.0).all()


PLUGIN = """
import functools
from algorithms.asktell import AskTellAlgorithm
from tests.test_asktell import Scripted

def make(pop_size=20, fault=""):
    return AskTellAlgorithm(functools.partial(Scripted, fault=fault), pop_size=pop_size, name="scripted")
"""


def test_a_campaign_records_a_run_with_bad_output_as_failed_and_goes_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark import Experiment
    from benchmark.experiments import campaign
    from benchmark.store import RunStore

    monkeypatch.chdir(tmp_path)  # module:callable plug-ins come from the current folder
    monkeypatch.syspath_prepend(str(ROOT))
    (tmp_path / "scripted_plugin.py").write_text(PLUGIN)
    exp = Experiment(
        name="bad", out=tmp_path / "out", problems=["zdt1"], seeds=1, budget=60, pop=20,
        algorithms=[("scripted_plugin:make", {"fault": "nan"}), "scripted_plugin:make"],
    )  # fmt: skip
    summary = campaign.run_campaign(exp)
    assert (summary.ran, summary.errors) == (2, 1)
    store = RunStore(exp.directory)
    (failed,) = store.errors()
    assert failed["config"]["algorithm"]["options"]["fault"] == "nan"
    assert "OptimizerOutputError" in failed["error"] and "x[19, 1] = nan" in failed["error"]
    assert len(store.keys()) == 1  # the good run completed and was stored


def test_bounds_must_be_finite_and_make_callable() -> None:
    with pytest.raises(TypeError, match=r"make=3 is not callable"):
        AskTellAlgorithm(3)  # type: ignore[arg-type]
    problem = get_problem("zdt1")
    problem.xu = np.full(problem.n_var, np.inf)
    with pytest.raises(
        ValueError, match=r"'scripted'|scripted: an ask/tell optimiser needs finite bounds"
    ):
        minimize(problem, scripted(), ("n_eval", 40), seed=1)


# --- the entries -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ENTRIES)
def test_entry_meets_the_contract(name: str) -> None:
    budget, pop = SMALL.get(name, DEFAULT_SMALL)
    check_entry(name, budget=budget, pop_size=pop, seed=3)


@pytest.mark.parametrize("name", ENTRIES)
def test_entry_is_reproducible_in_a_fresh_process(name: str) -> None:
    budget, pop = SMALL.get(name, DEFAULT_SMALL)
    factory = name.replace("-", "_")
    check_reproducible_in_fresh_process(
        f"algorithms.asktell.entries:{factory}", budget=budget, pop_size=pop
    )


def test_entries_record_the_library_version_and_state_how_constraints_reach_it() -> None:
    for name, library in (("optuna-tpe", optuna), ("ng-ngopt", nevergrad)):
        algorithm = algorithms.create(name, pop_size=10)
        assert algorithm.implementation == f"{library.__name__} {library.__version__}"
        entry = algorithms.describe(name)
        assert list(entry.options) == ["pop_size"]  # the run key: options, no library state
        assert (
            "set_constraint" if library is optuna else "constraint_violation"
        ) in entry.constraints


def test_a_run_stores_the_library_version(tmp_path: Path) -> None:
    from benchmark import Experiment
    from benchmark.experiments.cells import plan
    from benchmark.experiments.runner import execute

    exp = Experiment(
        name="v", out=tmp_path, problems=["zdt1"], algorithms=["ng-de"], seeds=1, budget=40, pop=20
    )
    cell = plan(exp)[0]
    result = execute(cell.key, cell.config)
    assert result.status == "ok", result.error
    assert result.details["implementation"] == f"nevergrad {nevergrad.__version__}"
    assert "nevergrad" not in json.dumps(cell.config.algorithm.options)


def test_listing_the_registry_imports_neither_library() -> None:
    code = "import sys, algorithms; algorithms.describe('ng-de'); print(sorted(m for m in ('optuna', 'nevergrad') if m in sys.modules))"
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


@pytest.mark.parametrize(("name", "module"), [("optuna-nsga2", "optuna"), ("ng-de", "nevergrad")])
def test_a_missing_library_says_what_to_install(
    name: str, module: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    with pytest.raises(
        OutsideLibraryMissing,
        match=rf"the {name} optimiser needs {module}.*pip install 'trajbench\[outside\]'",
    ):
        algorithms.create(name)


def test_optuna_sees_the_constraints() -> None:
    from algorithms.asktell._optuna import OptunaAskTell

    problem = get_problem("tnk")
    space = SearchSpace(xl=problem.xl, xu=problem.xu, n_obj=2, n_ieq=2, batch=8, budget=8, seed=1)
    adapter = OptunaAskTell(space, sampler="nsga2")
    x = adapter.ask(8)
    out = problem.evaluate(x, return_as_dictionary=True)
    adapter.tell(x, out["F"], out["G"])
    trials = adapter.study.trials
    assert [list(t.constraints.values()) for t in trials] == out["G"].tolist()


def test_the_optuna_4_path_constraints_func_runs_as_optuna_5s(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Without ``Trial.set_constraint`` (Optuna 4) the G rows go in as a user attribute that
    the sampler's ``constraints_func`` reads; the run must be the one Optuna 5's per-trial
    constraints give (same asks, batch after batch), so both paths feed NSGA-II alike."""
    from algorithms.asktell._optuna import OptunaAskTell

    problem = get_problem("tnk")

    def asks(adapter: OptunaAskTell) -> list[np.ndarray]:
        seen = []
        for _ in range(4):
            x = adapter.ask(10)
            out = problem.evaluate(x, return_as_dictionary=True)
            adapter.tell(x, out["F"], out["G"])
            seen.append(x)
        return seen

    space = SearchSpace(xl=problem.xl, xu=problem.xu, n_obj=2, n_ieq=2, batch=10, budget=40, seed=3)
    optuna5 = asks(OptunaAskTell(space, sampler="nsga2"))
    for cls in optuna.trial.Trial.__mro__:  # as Optuna 4: no class has the method
        if "set_constraint" in vars(cls):
            monkeypatch.delattr(cls, "set_constraint")
    adapter = OptunaAskTell(space, sampler="nsga2")
    assert not adapter.set_constraint
    optuna4 = asks(adapter)
    stored = [t.user_attrs["constraints"] for t in adapter.study.trials]
    assert len(stored) == 40 and any(max(g) > 0 for g in stored)  # some infeasible rows
    for a, b in zip(optuna5, optuna4, strict=True):
        np.testing.assert_array_equal(a, b)


def test_batched_tpe_with_the_constant_liar_has_no_near_duplicates() -> None:
    """Six batches of 20 on a 5-variable ZDT1, then the closest pair in the next batch: with
    the liar it is ≥ 0.04 apart in the unit box; without it (the pitfall) closer."""
    from algorithms.asktell._optuna import OptunaAskTell

    problem = get_problem("zdt1", n_var=5)

    def closest_pair(liar: bool) -> float:
        space = SearchSpace(
            xl=problem.xl, xu=problem.xu, n_obj=2, n_ieq=0, batch=20, budget=140, seed=1
        )
        adapter = OptunaAskTell(space, sampler="tpe", constant_liar=liar)
        for _ in range(6):
            x = adapter.ask(20)
            adapter.tell(x, problem.evaluate(x), np.zeros((20, 0)))
        x = adapter.ask(20)
        d = np.linalg.norm(x[:, None] - x[None], axis=2)
        return float(d[np.triu_indices(20, 1)].min())

    with_liar, without = closest_pair(True), closest_pair(False)
    assert with_liar >= 0.04, with_liar
    assert without < with_liar  # the check can fail: without the liar the batch bunches


def test_nevergrad_gets_its_reference_point_before_the_first_tell() -> None:
    from algorithms.asktell._nevergrad import NevergradAskTell, reference_point

    problem = get_problem("zdt1", n_var=5)
    space = SearchSpace(xl=problem.xl, xu=problem.xu, n_obj=2, n_ieq=0, batch=10, budget=30, seed=2)
    adapter = NevergradAskTell(space, optimizer="DE")
    x = adapter.ask(10)
    f = problem.evaluate(x)
    adapter.tell(x, f, np.zeros((10, 0)))
    want = f.max(axis=0) + 0.1 * (f.max(axis=0) - f.min(axis=0))
    assert np.allclose(adapter.upper_bounds, want) and np.allclose(reference_point(f), want)
    # the optimiser's own archive uses it, not an estimate
    assert np.allclose(adapter.optimizer._hypervolume_pareto._upper_bounds, want)


# --- the plug-in example of docs/outside.md ----------------------------------------------------


def test_the_docs_plug_in_example_is_short_and_meets_the_contract(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    text = (ROOT / "docs" / "outside.md").read_text()
    section = text.split("## Your own optimiser", 1)[1]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None
    code = block.group(1)
    assert len([line for line in code.splitlines() if line.strip()]) <= 15  # lines of code
    (tmp_path / "jitter_example.py").write_text(code)
    monkeypatch.syspath_prepend(str(tmp_path))  # a module, so the algorithm pickles
    module = importlib.import_module("jitter_example")
    from algorithms.testing import check_algorithm

    check_algorithm(module.jitter, budget=205, pop_size=20)
    problem = get_problem("zdt1")
    res = minimize(problem, module.jitter(), ("n_eval", 400), seed=1)
    first = problem.evaluate(np.full((1, problem.n_var), 0.5))
    # it optimises: its best sum of objectives beats the start (the box centre)
    assert res.F.sum(axis=1).min() < 0.8 * first.sum()


def test_nevergrad_never_turns_a_feasible_loss_into_nan() -> None:
    """Nevergrad 1.0.12 gives some feasible points the loss inf (their "distance" to its
    front); its penalty formula times a zero violation would make it NaN (a RuntimeWarning
    first). This run of ng-ngopt on tnk hits it when feasible rows are told a violation."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        minimize(
            get_problem("tnk"), algorithms.create("ng-ngopt", pop_size=40), ("n_eval", 530), seed=3
        )


def test_optuna_nsga2_generations_are_the_adapters_batches() -> None:
    """Optuna's first generation is random sampling (as pymoo's NSGA-II's initial population);
    with population_size = batch each later batch is exactly one bred generation. A batch
    that is not the population would mix generations (7 per batch: 0 for two batches)."""
    from algorithms.asktell._optuna import OptunaAskTell

    problem = get_problem("zdt1", n_var=5)

    def generations(batch: int) -> list[int]:
        space = SearchSpace(
            xl=problem.xl, xu=problem.xu, n_obj=2, n_ieq=0, batch=10, budget=30, seed=1
        )
        adapter = OptunaAskTell(space, sampler="nsga2")
        for _ in range(3):
            x = adapter.ask(batch)
            adapter.tell(x, problem.evaluate(x), np.zeros((batch, 0)))
        return [t.system_attrs["NSGAIISampler:generation"] for t in adapter.study.trials]

    assert generations(10) == [i // 10 for i in range(30)]
    assert generations(7) != [i // 7 for i in range(21)]


def test_pymoos_flow_through_populations_gives_the_same_run() -> None:
    from pymoo.core.evaluator import Evaluator

    problem = get_problem("tnk")
    arrays = minimize(problem, algorithms.create("ng-de", pop_size=20), ("n_eval", 110), seed=2)
    algorithm = algorithms.create("ng-de", pop_size=20)
    algorithm.evaluator = Evaluator()  # not an ArrayEvaluator: pymoo's infill/advance
    pops = minimize(problem, algorithm, ("n_eval", 110), seed=2)
    assert type(pops.algorithm.evaluator) is Evaluator and pops.algorithm.evaluator.n_eval == 110
    assert np.array_equal(arrays.F, pops.F) and np.array_equal(arrays.X, pops.X)
    assert np.array_equal(arrays.pop.get("X"), pops.pop.get("X"))
