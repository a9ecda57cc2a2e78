"""Evaluation on arrays: pymoo's ``Evaluator`` without a ``Population`` of ``Individual``
objects, for the algorithms that iterate on arrays (our MOPSO and :mod:`algorithms.native`),
and :class:`ArrayAlgorithm`, the pymoo ``Algorithm`` base of those written here."""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.evaluator import Evaluator
from pymoo.core.individual import Individual, calc_cv
from pymoo.core.problem import Problem


class ArrayEvaluator(Evaluator):
    """pymoo's ``Evaluator`` with an array interface: :meth:`eval_arrays` evaluates an
    (n, n_var) array of positions in one ``problem.evaluate`` call and counts the evaluations,
    without a Population of Individual objects.

    With this evaluator an algorithm iterates on arrays: the MOPSO's per-Individual
    bookkeeping cost 17 ms per iteration at n_P = 1000 against 2.4 ms of its own arithmetic.
    """

    def eval_arrays(
        self, problem: Problem, x: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F (n, n_obj), G (n, n_ieq), CV (n,)) of the positions ``x`` (n, n_var)."""
        f, g, _, cv = self.eval_all(problem, x)
        return f, g, cv

    def eval_all(
        self, problem: Problem, x: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray]:
        """(F, G, H (n, n_eq) or None without equality constraints, CV) of ``x``."""
        out = problem.evaluate(
            x, return_values_of=self.evaluate_values_of, return_as_dictionary=True
        )
        self.n_eval += len(x)
        f = np.asarray(out["F"], dtype=float).reshape(len(x), -1)
        g = out.get("G")
        g = np.zeros((len(x), 0)) if g is None else np.asarray(g, dtype=float).reshape(len(x), -1)
        h = out.get("H")
        h = None if h is None or not np.size(h) else np.asarray(h, dtype=float).reshape(len(x), -1)
        return f, g, h, constraint_violation(g, h)


def constraint_violation(g: np.ndarray, h: np.ndarray | None = None) -> np.ndarray:
    """pymoo's constraint violation (``Individual.CV``) of each row of G (n, k) and H (n, l),
    (n,); vectorised for pymoo's default scoring (the sum of max(0, g_j)), else row by row."""
    ieq = Individual.default_config()["cv_ieq"]
    if h is None and ieq == {"scale": None, "eps": 0.0, "pow": None, "func": np.sum}:
        if g.shape[1] == 0:
            return np.zeros(len(g))
        # as pymoo: the inequality part plus the (empty) equality part 0.0
        return np.sum(np.maximum(0.0, g), axis=1) + 0.0
    rows = [calc_cv(G=g[i], H=None if h is None else h[i]) for i in range(len(g))]
    return np.asarray(rows, dtype=float).reshape(-1)


class ArrayAlgorithm(Algorithm):
    """A pymoo ``Algorithm`` that evaluates through :class:`ArrayEvaluator`: the base of the
    algorithms written here (MOPSO, SMPSO, the ask/tell adapter). Its keyword arguments are
    pymoo's own (``minimize`` passes them too), so a subclass takes its options and forwards
    the rest: ``termination``, ``seed``, ``verbose``, ``callback``, ``save_history``,
    ``output`` and ``display``."""

    evaluator: ArrayEvaluator

    def __init__(
        self,
        *,
        termination: Any = None,
        seed: int | None = None,
        verbose: bool = False,
        callback: Any = None,
        save_history: bool = False,
        output: Any = None,
        display: Any = None,
    ) -> None:
        super().__init__(
            termination=termination,
            seed=seed,
            verbose=verbose,
            callback=callback,
            save_history=save_history,
            output=output,
            display=display,
            evaluator=ArrayEvaluator(),
        )
