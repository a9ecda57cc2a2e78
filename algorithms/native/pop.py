"""A population as arrays: what pymoo keeps in ``Individual`` objects, kept in one array per
attribute, so that an algorithm's generation costs numpy calls rather than Python calls per
individual.

Row ``i`` of every array describes the same individual. ``data`` carries the per-individual
attributes a survival or selection writes (pymoo's ``ind.set("rank", ...)``), one array of
length ``n`` per name.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Pop:
    """``X`` (n, n_var), ``F`` (n, n_obj), ``G`` (n, n_ieq), ``CV`` (n,), ``data``
    (name → (n, ...) array) and ``H`` (n, n_eq), None for a problem without equality
    constraints (``CV`` already counts them)."""

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    CV: np.ndarray
    data: dict[str, np.ndarray] = field(default_factory=dict)
    H: np.ndarray | None = None

    def with_data(self, **values: np.ndarray) -> Pop:
        """The same rows with ``values`` added to (or replacing entries of) ``data``."""
        return dataclasses.replace(self, data={**self.data, **values})

    def __len__(self) -> int:
        return len(self.X)

    @property
    def feasible(self) -> np.ndarray:
        """(n,) bool: pymoo's ``FEAS`` (CV ≤ 0, pymoo's default ``cv_eps``)."""
        return self.CV <= 0.0

    def take(self, index: np.ndarray | list[int]) -> Pop:
        """The rows ``index`` (in that order), as pymoo's ``pop[index]``; ``data`` follows."""
        idx = np.asarray(index, dtype=np.intp).reshape(-1)
        return Pop(
            self.X[idx],
            self.F[idx],
            self.G[idx],
            self.CV[idx],
            {k: v[idx] for k, v in self.data.items()},
            None if self.H is None else self.H[idx],
        )

    @staticmethod
    def merge(*parts: Pop) -> Pop:
        """The rows of ``parts`` in order (pymoo's ``Population.merge``). An attribute that
        only some parts have is filled with NaN in the others (pymoo's ``ind.get`` gives
        None); ``H`` is kept when every part has it."""
        data: dict[str, np.ndarray] = {}
        for name in set().union(*(p.data.keys() for p in parts)):
            shape = next(p.data[name].shape[1:] for p in parts if name in p.data)
            data[name] = np.concatenate(
                [p.data.get(name, np.full((len(p), *shape), np.nan)) for p in parts]
            )
        h = [p.H for p in parts]
        return Pop(
            np.concatenate([p.X for p in parts]),
            np.concatenate([p.F for p in parts]),
            np.concatenate([p.G for p in parts]),
            np.concatenate([p.CV for p in parts]),
            data,
            None if any(v is None for v in h) else np.concatenate(h),  # type: ignore[arg-type]
        )

    @staticmethod
    def empty(n_var: int, n_obj: int, n_ieq: int) -> Pop:
        return Pop(np.empty((0, n_var)), np.empty((0, n_obj)), np.empty((0, n_ieq)), np.empty(0))


def split_by_feasibility(pop: Pop) -> tuple[np.ndarray, np.ndarray]:
    """(feasible rows, infeasible rows sorted by CV), as pymoo's ``split_by_feasibility`` with
    ``sort_infeas_by_cv=True`` (numpy's default quicksort, as pymoo calls it)."""
    feas = pop.feasible
    feasible = np.flatnonzero(feas)
    infeasible = np.flatnonzero(~feas)
    return feasible, infeasible[np.argsort(pop.CV[infeasible])]
