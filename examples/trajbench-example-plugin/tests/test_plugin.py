"""The plug-in's own tests: trajbench's shipped contract kits, called on our factories."""

from __future__ import annotations

import numpy as np
from trajbench_example import epsilon_plus, make_pareto_es, make_truss

import algorithms.testing
import problems.testing


def test_pareto_es_meets_the_optimiser_contract() -> None:
    algorithms.testing.check_algorithm(make_pareto_es)


def test_pareto_es_is_reproducible_in_a_fresh_process() -> None:
    algorithms.testing.check_reproducible_in_fresh_process("trajbench_example:make_pareto_es")


def test_truss_meets_the_problem_contract() -> None:
    problems.testing.check_problem(make_truss, declared_options={"max_stress": 1e5})


def test_epsilon_plus_by_hand() -> None:
    # the front must move by 0.2 in f2 to weakly dominate the reference point (0.3, 0.3)
    front = np.array([[0.1, 0.5], [0.5, 0.1]])
    reference = np.array([[0.0, 1.0], [1.0, 0.0], [0.3, 0.3]])
    assert epsilon_plus(front, reference) == 0.2
