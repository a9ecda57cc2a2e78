"""One contract, every registered optimiser: the kit plug-ins use (``algorithms.testing``)
applied to each entry, plus proof that the kit fails broken optimisers."""

from __future__ import annotations

import copy
import functools
import json
import os
import subprocess
import sys
from typing import Any

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population

import algorithms
from algorithms.random_search import RandomSearch
from algorithms.testing import (
    check_algorithm,
    check_entry,
    check_reproducible_in_fresh_process,
    run_digest,
)

#: every entry but those tagged paper-scale (same code as another entry, far larger),
#: needs-graph (ipopt-ms: the kit's problems offer no CasADi graph; tests/test_ipopt_ms.py) and
#: outside (Optuna's and Nevergrad's: tests/test_asktell.py runs the kit on them at budgets
#: their libraries' own cost per trial allows)
NAMES = [
    n
    for n in algorithms.names()
    if not {"paper-scale", "needs-graph", "outside"} & algorithms.describe(n).tags
]
BUDGET, POP, SEED = 530, 40, 3

#: Entries whose fresh algorithm does not pickle today (none since the array-native classes:
#: pymoo's decorated comparison functions and lambdas are gone). Each must fail the kit on
#: that check alone (the kit's last one); when one starts to pickle its test fails, and the
#: entry is to be removed from here.
KNOWN_UNPICKLABLE: dict[str, str] = {}


@pytest.mark.parametrize("name", NAMES)
def test_entry_meets_the_contract(name: str) -> None:
    known = KNOWN_UNPICKLABLE.get(name)
    if known is None:
        check_entry(name, budget=BUDGET, pop_size=POP, seed=SEED)
        return
    with pytest.raises(AssertionError, match=r"the fresh algorithm does not pickle"):
        check_entry(name, budget=BUDGET, pop_size=POP, seed=SEED)
    pytest.xfail(f"passes every check but pickling: {known}")


def registry_digests(names: list[str]) -> dict[str, str]:
    """``run_digest`` of every named entry on tnk (called here and in the fresh process)."""
    return {
        name: run_digest(
            functools.partial(algorithms.create, name),
            problem="tnk",
            budget=BUDGET,
            pop_size=POP,
            seed=SEED,
        )
        for name in names
    }


def test_same_seed_same_result_in_a_fresh_process_for_every_entry() -> None:
    """One interpreter for all entries (the kit's per-factory check would start one each)."""
    here = registry_digests(NAMES)
    code = (
        "import json, sys; from tests.test_algorithm_contract import registry_digests; "
        "print(json.dumps(registry_digests(json.loads(sys.argv[1]))))"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p or os.getcwd() for p in sys.path))
    env.pop("PYTHONHASHSEED", None)  # the fresh process hashes strings differently
    done = subprocess.run(
        [sys.executable, "-c", code, json.dumps(NAMES)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    there = json.loads(done.stdout.strip().splitlines()[-1])
    differ = sorted(name for name in NAMES if there.get(name) != here[name])
    assert not differ, f"same seed, different result in a fresh process: {', '.join(differ)}"


def test_unknown_names_and_options_are_rejected_with_the_valid_ones() -> None:
    # the closest names, best first (difflib breaks ties by name, descending), then all
    unknown = r"unknown algorithm 'nsga'\. Did you mean [^?]*'nsga2'[^?]*\? Valid algorithms: "
    with pytest.raises(ValueError, match=unknown + r".*\bnsga2\b"):
        algorithms.create("nsga")
    with pytest.raises(ValueError, match=unknown):
        check_entry("nsga")
    with pytest.raises(ValueError, match=r"no option\(s\) 'popsize'; valid options: pop_size"):
        algorithms.create("nsga2", popsize=10)
    with pytest.raises(
        ValueError, match=r"pop_size=0 is out of range; it must be an integer in \[2, "
    ):
        algorithms.create("random", pop_size=0)
    with pytest.raises(ValueError, match=r"c1 \+ c2"):
        algorithms.create("mopso", c1=1.0, c2=1.0)


def test_every_entry_documents_constraints_and_options() -> None:
    for name in algorithms.names():  # paper-scale ones included: this builds nothing
        entry = algorithms.describe(name)
        assert entry.description and entry.constraints, name
        assert "pop_size" in entry.options, name


def test_mopso_paper_preset() -> None:
    alg = algorithms.create("mopso-paper")
    assert (alg.config.pop_size, alg.config.archive_size) == (1000, 1500)
    assert alg.config.c1 == alg.config.c2 == 2.05


# --------------------------------------------------------------------------------------------
# the kit on factories given by import path, as a plug-in's tests would use it


def random_factory(*, pop_size: int = 100) -> Any:
    """A plug-in style factory: importable as ``tests.test_algorithm_contract:random_factory``."""
    return algorithms.create("random", pop_size=pop_size)


class HashSeeded(RandomSearch):
    """Mixes ``hash()`` of a string into its seed: same result within a process, not across."""

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        super()._setup(problem, **kwargs)
        self.random_state = np.random.default_rng([self.seed, hash("trajbench") & 0xFFFF_FFFF])


def test_fresh_process_check_passes_an_importable_factory() -> None:
    check_reproducible_in_fresh_process("tests.test_algorithm_contract:random_factory", seed=SEED)


def test_fresh_process_check_catches_state_outside_the_seed() -> None:
    check_algorithm(HashSeeded, problems=["zdt1"])  # reproducible within one process
    with pytest.raises(AssertionError, match=r"HashSeeded: seed 3 on tnk gives a different result"):
        check_reproducible_in_fresh_process("tests.test_algorithm_contract:HashSeeded")
    with pytest.raises(ValueError, match=r"'package.module:callable'"):
        check_reproducible_in_fresh_process("tests.test_algorithm_contract.HashSeeded")


# --------------------------------------------------------------------------------------------
# broken optimisers the kit must catch (module level, so that the good ones pickle)


class OutOfBounds(RandomSearch):
    """Evaluates one point of every batch beyond the upper bounds."""

    def _draw(self) -> Population:
        x = super()._draw().get("X")
        x[0] = self.problem.xu + 0.5
        return Population.new(X=x)


def over_budget(*, pop_size: int = 100) -> NSGA2:
    """pymoo's own NSGA-II: its last generation runs past an ("n_eval", B) budget."""
    return NSGA2(pop_size=pop_size)


class Stingy(RandomSearch):
    """Stops after half the budget."""

    def has_next(self) -> bool:
        return bool(self.evaluator.n_eval < self.termination.n_max_evals // 2)


class DominatedFront(RandomSearch):
    """Reports its last batch, dominated points included."""

    def _set_optimum(self) -> None:
        self.opt = self.pop


class UnevaluatedFront(RandomSearch):
    """Reports its front with X moved after evaluation."""

    def _set_optimum(self) -> None:
        self.opt = copy.deepcopy(self.front)
        self.opt.set("X", self.opt.get("X") * 0.999)


class InfeasibleFront(RandomSearch):
    """Adds one infeasible evaluated point to its feasible front."""

    stray: Population | None = None

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        super()._advance(infills, **kwargs)
        assert infills is not None
        bad = np.flatnonzero(np.asarray(infills.get("CV")).ravel() > 0)
        if len(bad) and self.stray is None:
            self.stray = infills[bad[:1]]

    def _set_optimum(self) -> None:
        super()._set_optimum()
        if self.stray is not None:
            self.opt = Population.merge(self.opt, self.stray)


class IgnoresSeed(RandomSearch):
    def _setup(self, problem: Any, **kwargs: Any) -> None:
        super()._setup(problem, **kwargs)
        self.random_state = np.random.default_rng(0)


class Unseeded(RandomSearch):
    def _setup(self, problem: Any, **kwargs: Any) -> None:
        super()._setup(problem, **kwargs)
        self.random_state = np.random.default_rng()


def unpicklable(*, pop_size: int = 100) -> RandomSearch:
    alg = RandomSearch(pop_size=pop_size)
    alg.on_generation = lambda: None
    return alg


def without_pop_size() -> RandomSearch:
    return RandomSearch()


def not_an_algorithm(*, pop_size: int = 100) -> str:
    return "nsga2"


@pytest.mark.parametrize(
    ("factory", "problem", "message"),
    [
        (OutOfBounds, "zdt1", r"OutOfBounds: zdt1: evaluated x\[0\] = 1\.5 outside its bounds"),
        (over_budget, "zdt1", r"over_budget: zdt1: evaluated 560 points, more than the budget"),
        (Stingy, "zdt1", r"Stingy: zdt1: evaluated only 280 points of a budget of 530"),
        (DominatedFront, "zdt1", r"DominatedFront: zdt1: the reported front .* dominated"),
        (UnevaluatedFront, "zdt1", r"UnevaluatedFront: zdt1: reported point 0 .* never evaluated"),
        (InfeasibleFront, "tnk", r"InfeasibleFront: tnk: reported 1 infeasible points"),
        (IgnoresSeed, "zdt1", r"IgnoresSeed: zdt1: seeds 3 and 4 gave bit-identical results"),
        (Unseeded, "zdt1", r"Unseeded: zdt1: two runs with seed 3 gave different results"),
        (unpicklable, "zdt1", r"unpicklable: the fresh algorithm does not pickle"),
        (without_pop_size, "zdt1", r"without_pop_size: factory\(pop_size=40\) raised TypeError"),
        (not_an_algorithm, "zdt1", r"not_an_algorithm: .* returned str, not a pymoo Algorithm"),
    ],
    ids=lambda v: getattr(v, "__name__", None),
)
def test_the_kit_catches_a_broken_optimiser(factory: Any, problem: str, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_algorithm(factory, problems=[problem])


def test_the_kit_passes_a_sound_optimiser_and_validates_its_own_arguments() -> None:
    check_algorithm(RandomSearch, problems=["tnk"])
    with pytest.raises(ValueError, match=r"budget=0 is out of range; it must be an integer >= 1"):
        check_algorithm(RandomSearch, budget=0)
    with pytest.raises(ValueError, match=r"neither a pymoo problem name nor a pymoo Problem"):
        check_algorithm(RandomSearch, problems=[3])
