"""The registry entries of the outside optimisers (Optuna, Nevergrad) and their factories.

Registering imports neither library: a factory imports its library when called (so a
missing one fails at ``algorithms.create`` with what to install) and records its version on
the algorithm (``implementation``, e.g. ``"optuna 5.1.0"``), which a run stores in its
details. The run key holds the entry's options only, never library state.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from .._registry import register
from ..population import check_pop_size
from ._libraries import require, version_of
from ._nevergrad import NevergradAskTell
from ._optuna import OptunaAskTell

if TYPE_CHECKING:
    from .algorithm import AskTellAlgorithm


def _optuna(name: str, sampler: str, pop_size: int) -> AskTellAlgorithm:
    size = check_pop_size(pop_size)
    if sampler == "nsga2" and size < 2:
        raise ValueError(
            f"pop_size={pop_size!r}: Optuna's NSGA-II needs a population of at least 2"
        )
    library = require("optuna", name)
    from .algorithm import AskTellAlgorithm

    return AskTellAlgorithm(
        functools.partial(OptunaAskTell, sampler=sampler, who=name),
        pop_size=size,
        name=name,
        implementation=version_of(library),
    )


def _nevergrad(name: str, optimizer: str, pop_size: int) -> AskTellAlgorithm:
    size = check_pop_size(pop_size)
    library = require("nevergrad", name)
    from .algorithm import AskTellAlgorithm

    return AskTellAlgorithm(
        functools.partial(NevergradAskTell, optimizer=optimizer, who=name),
        pop_size=size,
        name=name,
        implementation=version_of(library),
    )


def optuna_nsga2(*, pop_size: int = 100) -> AskTellAlgorithm:
    """Optuna's NSGAIISampler (population = pop_size) through the ask/tell adapter."""
    return _optuna("optuna-nsga2", "nsga2", pop_size)


def optuna_tpe(*, pop_size: int = 100) -> AskTellAlgorithm:
    """Optuna's multi-objective TPESampler (multivariate, constant liar), pop_size asks per batch."""
    return _optuna("optuna-tpe", "tpe", pop_size)


def ng_de(*, pop_size: int = 100) -> AskTellAlgorithm:
    """Nevergrad's DE in multi-objective mode, pop_size asks per batch."""
    return _nevergrad("ng-de", "DE", pop_size)


def ng_ngopt(*, pop_size: int = 100) -> AskTellAlgorithm:
    """Nevergrad's NGOpt portfolio in multi-objective mode, pop_size asks per batch."""
    return _nevergrad("ng-ngopt", "NGOpt", pop_size)


_OPTUNA_CONSTRAINTS = (
    "Optuna's own: each G value set with trial.set_constraint before the tell (Optuna 4: "
    "constraints_func); the sampler ranks feasible trials first, then by total violation"
)
_NEVERGRAD_CONSTRAINTS = (
    "Nevergrad's tell(..., constraint_violation=max(G, 0)): a penalty on the hypervolume "
    "loss, violating points kept out of its Pareto archive"
)
_FRONT = "; the reported front is the feasible non-dominated set of everything evaluated"


def register_entries() -> None:
    """Register the Optuna and Nevergrad entries (imports neither library)."""
    register(
        "optuna-nsga2",
        optuna_nsga2,
        description="Optuna's NSGA-II sampler (pip install 'trajbench[outside]'); its first "
        "generation is uniform random sampling, as pymoo's NSGA-II",
        constraints=_OPTUNA_CONSTRAINTS + _FRONT,
        tags=("outside",),
    )
    register(
        "optuna-tpe",
        optuna_tpe,
        description="Optuna's multi-objective TPE, multivariate, constant liar for batched "
        "asks (pip install 'trajbench[outside]'); cost per trial grows with the trials",
        constraints=_OPTUNA_CONSTRAINTS + _FRONT,
        tags=("outside",),
    )
    register(
        "ng-de",
        ng_de,
        description="Nevergrad's DE in multi-objective mode, reference point fixed from the "
        "first batch (pip install 'trajbench[outside]')",
        constraints=_NEVERGRAD_CONSTRAINTS + _FRONT,
        tags=("outside",),
    )
    register(
        "ng-ngopt",
        ng_ngopt,
        description="Nevergrad's NGOpt portfolio in multi-objective mode, reference point "
        "fixed from the first batch (pip install 'trajbench[outside]')",
        constraints=_NEVERGRAD_CONSTRAINTS + _FRONT,
        tags=("outside",),
    )
