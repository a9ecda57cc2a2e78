"""Optuna's samplers behind the ask/tell protocol.

One study per run (in memory), one trial per asked row, all rows of a batch asked before any
is told. The variables are ``x0 … x{n-1}``, ``FloatDistribution(xl_j, xu_j)`` each, fixed at
ask time so every trial has the same search space (multivariate TPE and NSGA-II sample
relative to it). Constraints reach Optuna as its documentation says (g <= 0 feasible, Optuna's
convention too): from Optuna 5 each value of a trial's G row is set with
``trial.set_constraint("g{j}", g_j)`` before the tell (``constraints_func`` is deprecated
there); with Optuna 4 the row is stored as the user attribute ``constraints`` and the
sampler's ``constraints_func`` reads it back. Both samplers then rank feasible trials first
and infeasible ones by their total violation. A row whose F or G holds NaN, or whose F is
not finite, is told as a failed trial (Optuna refuses NaN values); the samplers skip it.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from ._libraries import require
from .protocol import SearchSpace

SAMPLERS = ("nsga2", "tpe")


def constraints_of(trial: Any) -> Sequence[float]:
    """Optuna's ``constraints_func``: the G row stored with the trial (g <= 0 feasible)."""
    return tuple(trial.user_attrs["constraints"])


class OptunaAskTell:
    """Optuna ``sampler`` (``"nsga2"``: ``NSGAIISampler(population_size=batch)``; ``"tpe"``:
    ``TPESampler(multivariate=True, constant_liar=...)``) seeded with ``space.seed``."""

    def __init__(
        self, space: SearchSpace, *, sampler: str, constant_liar: bool = True, who: str = "optuna"
    ) -> None:
        if sampler not in SAMPLERS:
            raise ValueError(f"sampler={sampler!r} is not one of {', '.join(SAMPLERS)}")
        optuna = require("optuna", who)
        self._optuna = optuna
        # Optuna logs every trial at INFO: thousands of lines per run
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        # Optuna 5's per-trial constraints, else (Optuna 4) the sampler's constraints_func
        self.set_constraint = hasattr(optuna.trial.Trial, "set_constraint")
        constraints = constraints_of if space.n_ieq and not self.set_constraint else None
        with warnings.catch_warnings():
            # multivariate TPE and constraints_func are flagged experimental
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            if sampler == "nsga2":
                chosen = optuna.samplers.NSGAIISampler(
                    population_size=space.batch, seed=space.seed, constraints_func=constraints
                )
            else:
                chosen = optuna.samplers.TPESampler(
                    multivariate=True,
                    constant_liar=constant_liar,
                    seed=space.seed,
                    constraints_func=constraints,
                )
        self.study = optuna.create_study(directions=["minimize"] * space.n_obj, sampler=chosen)
        self.names = [f"x{j}" for j in range(space.n_var)]
        self.distributions = {
            name: optuna.distributions.FloatDistribution(float(lo), float(hi))
            for name, lo, hi in zip(self.names, space.xl, space.xu, strict=True)
        }
        self.has_constraints = bool(space.n_ieq)
        self.pending: list[Any] = []

    def ask(self, n: int) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", self._optuna.exceptions.ExperimentalWarning)
            trials = [self.study.ask(self.distributions) for _ in range(n)]
        self.pending.extend(trials)
        return np.array([[t.params[name] for name in self.names] for t in trials], dtype=float)

    def tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        trials, self.pending = self.pending[: len(x)], self.pending[len(x) :]
        failed = self._optuna.trial.TrialState.FAIL
        for trial, fi, gi in zip(trials, f, g, strict=True):
            if not np.isfinite(fi).all() or np.isnan(gi).any():
                self.study.tell(trial, state=failed)
                continue
            if self.has_constraints and self.set_constraint:
                for j, value in enumerate(gi):
                    trial.set_constraint(f"g{j}", float(value))
            elif self.has_constraints:
                trial.set_user_attr("constraints", [float(v) for v in gi])
            self.study.tell(trial, [float(v) for v in fi])
