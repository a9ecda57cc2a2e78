"""The optional hooks between an experiment's runner, its problems and its optimisers, each
a typed :class:`~typing.Protocol`: an object has the hook when it has the method
(``isinstance(obj, Prepares)``), and the runner calls nothing it has not declared here.
docs/extending/algorithms.md says when each is called.

On an optimiser (a pymoo ``Algorithm``):

* :class:`Prepares`: ``prepare(problem)`` builds what the optimiser needs of the problem
  (``ipopt-ms`` compiles its Jacobian) in the run's set-up, never inside its clock;
* :class:`Reports`: ``run_report()`` returns a JSON-ready mapping about the finished run,
  stored in the record's ``details``.

On the problem an optimiser is given (the runner's archiving wrapper has it):

* :class:`ChargesEvaluations`: ``charge_evaluations(n, seconds)`` counts ``n`` evaluation
  equivalents that evaluated no point (a derivative), so budgets and logs stay honest.

On a problem:

* :class:`EvaluatorFacts`: ``evaluator_facts()`` says which compiled evaluator it used
  (``signature``, ``backend``, ``path``), recorded with each run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Prepares(Protocol):
    def prepare(self, problem: Any) -> None: ...


@runtime_checkable
class Reports(Protocol):
    def run_report(self) -> Mapping[str, Any]: ...


@runtime_checkable
class ChargesEvaluations(Protocol):
    def charge_evaluations(self, n: int, seconds: float) -> None: ...


@runtime_checkable
class EvaluatorFacts(Protocol):
    def evaluator_facts(self) -> Mapping[str, Any]: ...
