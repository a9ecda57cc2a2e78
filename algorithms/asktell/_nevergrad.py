"""Nevergrad's optimisers behind the ask/tell protocol, in multi-objective mode.

One optimiser per run on ``ng.p.Array(lower=xl, upper=xu)``, its generator seeded with
``space.seed``, told the run's budget and ``num_workers = batch`` (a whole batch is asked
before any of it is told). Multi-objective mode: Nevergrad scalarises a loss vector by its
hypervolume archive, whose upper bounds (the reference point) it estimates from the first
tells unless one is given; here it is given before the first tell, from the first batch:
per objective the largest finite value plus 10 % of the batch's spread (1 where the spread
is 0), so the reference is a deterministic function of the run, and is recorded on
``upper_bounds``. Constraints reach Nevergrad as its ``tell(..., constraint_violation=...)``
documents: the vector max(g, 0) (> 0 violated), which it turns into a penalty on the loss
and keeps violating points out of its Pareto archive. It is passed for violating rows only:
Nevergrad 1.0.12 gives some points the loss inf (a point that adds no hypervolume gets its
distance to the front, inf when no point of the front it compares with dominates it), and
its penalty formula multiplies that loss by the violation, so a feasible point's zero
violation makes it NaN (inf · 0); without a violation the penalty is 0 anyway. A row whose F is not finite is told
the loss 5e20 in every objective (Nevergrad clips larger values to it anyway).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ._libraries import require
from .protocol import SearchSpace

_FAILED_LOSS = 5.0e20


def reference_point(f: np.ndarray) -> np.ndarray:
    """Upper bounds (n_obj,) for Nevergrad's hypervolume archive from a first batch f (k, n_obj):
    the column maxima of the finite rows plus 10 % of their spread (1 where it is 0)."""
    finite = f[np.isfinite(f).all(axis=1)]
    if not len(finite):
        return np.full(f.shape[1], _FAILED_LOSS)
    top, bottom = finite.max(axis=0), finite.min(axis=0)
    spread = top - bottom
    return top + np.where(spread > 0, 0.1 * spread, 1.0)


class NevergradAskTell:
    """Nevergrad optimiser ``optimizer`` (a name of ``ng.optimizers.registry``, e.g. ``"DE"``,
    ``"NGOpt"``)."""

    def __init__(self, space: SearchSpace, *, optimizer: str, who: str = "nevergrad") -> None:
        ng = require("nevergrad", who)
        self._ng = ng
        if optimizer not in ng.optimizers.registry:
            raise ValueError(f"{optimizer!r} is not a Nevergrad optimiser name")
        param = ng.p.Array(init=(space.xl + space.xu) / 2.0, lower=space.xl, upper=space.xu)
        param.random_state = np.random.RandomState(space.seed)
        self.optimizer = ng.optimizers.registry[optimizer](
            parametrization=param, budget=space.budget, num_workers=space.batch
        )
        self.has_constraints = bool(space.n_ieq)
        self.multiobjective = space.n_obj > 1
        self.upper_bounds: np.ndarray | None = None
        self.pending: list[Any] = []

    def ask(self, n: int) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", self._ng.errors.NevergradWarning)
            candidates = [self.optimizer.ask() for _ in range(n)]
        self.pending.extend(candidates)
        return np.array([c.value for c in candidates], dtype=float)

    def tell(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        if self.multiobjective and self.upper_bounds is None:
            self.upper_bounds = reference_point(f)
            # Nevergrad's documented way to fix the reference before the first tell
            self.optimizer.tell(self._ng.p.MultiobjectiveReference(), self.upper_bounds)
        candidates, self.pending = self.pending[: len(x)], self.pending[len(x) :]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", self._ng.errors.NevergradWarning)
            for candidate, fi, gi in zip(candidates, f, g, strict=True):
                loss = np.where(np.isfinite(fi), fi, _FAILED_LOSS)
                violation = np.maximum(gi, 0.0) if self.has_constraints else None
                if violation is not None and not (violation > 0).any():
                    violation = None  # see the module docstring: inf * 0 in Nevergrad
                self.optimizer.tell(candidate, loss, constraint_violation=violation)
