"""The indicator table: every quality indicator the report, the plots and the CLI compute.

An indicator is a function ``value = fn(front, reference)`` of two ``(n, m)`` arrays of
*minimised* objective vectors, both normalised by the reference set's ideal and nadir points
(so the reference set spans [0, 1] in every objective), returning a float. Its entry says
whether higher is better, whether it is Pareto compliant, and its value for an empty front
(the function is never called with one). A value that the indicator cannot define for a
degenerate front (e.g. a spread of one point) is returned as NaN and counted as the worst
value in every statistic.

Register your own with :func:`register` (or the ``trajbench.indicators`` entry-point group);
adding one is one registration: report, summary, box plots and the CLI loop over the table,
in the order of :func:`names` (the built-ins below in this order, then plug-ins by name).
The table, :data:`REGISTRY`, is a :class:`~algorithms.core.registry.Registry`, the type that
also holds the problems and the optimisers (it lives in ``algorithms.core`` because
``problems/`` may not import this layer).

The built-ins (on the normalised sets: the reference set's ideal at 0 and nadir at 1,
:data:`NORMALISATION`): ``hv`` (the hypervolume at the nadir, or minus the distance to the
region dominating it when no point does, as COCO's bbob-biobj; −inf for an empty front),
``rel_hv`` (hv / hv of the reference set), ``gspread`` (Δ* of Zhou et al. 2006, Deb's Δ
for two objectives; not Pareto compliant) and ``igd_plus``. The underlying functions
(:func:`hypervolume`, :func:`igd_plus`, :func:`spread`, :func:`generalized_spread`,
:func:`spacing`, :func:`normalize`) take raw arrays and are re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from algorithms.core.registry import BUILTIN, Registry, first_doc_line

from .analysis.indicators import (
    generalized_spread,
    hypervolume,
    hypervolume_or_distance,
    igd_plus,
    normalize,
    spacing,
    spread,
)

__all__ = [
    "NORMALISATION",
    "REF_POINT",
    "REGISTRY",
    "IndicatorEntry",
    "describe",
    "generalized_spread",
    "hypervolume",
    "hypervolume_or_distance",
    "igd_plus",
    "names",
    "normalised_hypervolume",
    "normalize",
    "register",
    "spacing",
    "spread",
    "unregister",
]

#: hypervolume reference point in every normalised objective: the reference set's nadir
REF_POINT = 1.0

#: how normalised numbers are made, recorded in every report's reference.json: the
#: reference set's ideal → 0 and nadir → 1 in every objective, hv at the nadir (1, …, 1), or
#: minus the distance to the region dominating the nadir when no point dominates it
NORMALISATION = "coco-v2"
IndicatorFunction = Callable[[np.ndarray, np.ndarray], float]


@dataclass(frozen=True)
class IndicatorEntry:
    """A registered indicator and its facts (see the module docstring)."""

    name: str
    function: IndicatorFunction
    higher_is_better: bool
    pareto_compliant: bool
    empty_value: float
    description: str = ""
    origin: str = BUILTIN

    def compute(self, front: np.ndarray, reference: np.ndarray) -> float:
        """The indicator of a normalised ``front`` (n, m) against the normalised
        ``reference`` (r, m); ``empty_value`` for an empty front or reference set."""
        if len(front) == 0 or len(reference) == 0:
            return float(self.empty_value)
        return float(self.function(front, reference))


#: every indicator entry, built-ins and plug-ins
REGISTRY: Registry[IndicatorEntry] = Registry("indicator", IndicatorEntry)


def register(
    name: str,
    function: IndicatorFunction,
    *,
    higher_is_better: bool,
    pareto_compliant: bool,
    empty_value: float | None = None,
    description: str = "",
    origin: str = BUILTIN,
    replace: bool = False,
) -> IndicatorEntry:
    """Add an indicator; ``empty_value`` defaults to the worst value (−inf or +inf).

    Raises ``ValueError`` for a taken name (unless ``replace=True``) and ``TypeError`` for a
    function that is not callable.
    """
    REGISTRY.check_new(name, replace=replace)
    REGISTRY.check_callable(name, function, role="function")
    if not isinstance(higher_is_better, bool) or not isinstance(pareto_compliant, bool):
        raise TypeError(f"indicator {name!r}: higher_is_better and pareto_compliant must be bool")
    worst = -math.inf if higher_is_better else math.inf
    entry = IndicatorEntry(
        name=name,
        function=function,
        higher_is_better=higher_is_better,
        pareto_compliant=pareto_compliant,
        empty_value=worst if empty_value is None else float(empty_value),
        description=description or first_doc_line(function),
        origin=origin,
    )
    return REGISTRY.add(entry, replace=replace)


def unregister(name: str) -> IndicatorEntry:
    """Take indicator ``name`` out of the table and return its entry (``ValueError`` for an
    unknown name): for tests and plug-in authors who register one for a while."""
    return REGISTRY.remove(name)


def names() -> list[str]:
    """Registered indicator names: the built-ins in registration order (``hv``, ``rel_hv``,
    ``gspread``, ``igd_plus``), then the plug-ins sorted (the rule of
    :mod:`algorithms.core.registry`)."""
    return REGISTRY.names()


def describe(name: str) -> IndicatorEntry:
    """The entry for ``name``; unknown names raise ``ValueError`` with the closest match."""
    return REGISTRY.describe(name)


def normalised_hypervolume(front: np.ndarray) -> float:
    """The ``hv`` of a normalised front (n, m): its hypervolume at (REF_POINT, …) when a
    point dominates the nadir, else minus its distance to the region that does
    (:func:`hypervolume_or_distance`, COCO's bbob-biobj indicator); −inf for an empty front
    (no feasible point: the worst value)."""
    front = np.asarray(front, dtype=float)
    if not len(front):
        return -math.inf
    return hypervolume_or_distance(front, np.full(front.shape[1], REF_POINT))


def _hv(front: np.ndarray, reference: np.ndarray) -> float:
    return normalised_hypervolume(front)


def _rel_hv(front: np.ndarray, reference: np.ndarray) -> float:
    full = normalised_hypervolume(reference)
    return normalised_hypervolume(front) / full if full > 0 else math.nan


def _gspread(front: np.ndarray, reference: np.ndarray) -> float:
    fn = spread if front.shape[1] == 2 else generalized_spread
    return fn(front, reference)


def _igd_plus(front: np.ndarray, reference: np.ndarray) -> float:
    return igd_plus(front, reference)


register(
    "hv",
    _hv,
    higher_is_better=True,
    pareto_compliant=True,
    description="hypervolume of the normalised front at the nadir (1, …, 1); minus the "
    "distance to the region dominating the nadir when no point dominates it",
)
register(
    "rel_hv",
    _rel_hv,
    higher_is_better=True,
    pareto_compliant=True,
    description="hv / hv of the reference set",
)
register(
    "gspread",
    _gspread,
    higher_is_better=False,
    pareto_compliant=False,
    empty_value=math.nan,
    description="generalised spread Δ* (Deb's Δ for two objectives); NaN below two points",
)
register(
    "igd_plus",
    _igd_plus,
    higher_is_better=False,
    pareto_compliant=True,
    description="IGD+ to the normalised reference set (weakly Pareto compliant)",
)
