"""Name → factory registry of benchmark problems.

The store, :data:`REGISTRY`, is a :class:`~algorithms.core.registry.Registry` (the type that
also holds the optimisers and the indicators, on catalogue: it validates and orders names and
refuses duplicates); this module adds what a problem entry must satisfy. A factory takes
keyword options and returns a pymoo ``Problem``. Its options are read from its signature
(keyword-usable parameters with defaults); a factory taking ``**options`` declares them
explicitly with ``options={name: default}``. Entries carry the facts the benchmark needs
instead of name checks: objective labels and units, whether the problem has an analytic
Pareto front, which options only change how it is computed, tags.

Plug-ins (entry points of the group ``trajbench.problems``, ``module:callable`` paths) are
loaded by the benchmark layer (``benchmark.plugins``), which registers them here with their
origin. Layering: this package never imports the benchmark; the registry type comes from
``algorithms.core``, the project's domain-free building blocks (importing it loads the
``algorithms`` package, which never imports ``problems``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from pymoo.core.problem import Problem

from algorithms.core.registry import BUILTIN, Registry, first_doc_line, qualname

Factory = Callable[..., Problem]


@dataclass(frozen=True)
class ProblemEntry:
    """A registered problem and its facts.

    ``options`` maps every option to its default; ``objectives`` are axis labels with units
    (empty: ``f1, f2, ...``); ``analytic_front`` says that ``pareto_front()`` of the built
    problem is the true front (else the report uses the union of all runs);
    ``execution_options`` change how, not what, is computed (honoured, not hashed into run
    keys); ``tags`` label the entry (``robot``: it has trajectories to draw); ``origin`` is
    ``built-in`` or where a plug-in came from.
    """

    name: str
    factory: Factory
    description: str
    options: Mapping[str, Any] = field(default_factory=dict)
    objectives: tuple[str, ...] = ()
    analytic_front: bool = False
    execution_options: frozenset[str] = frozenset()
    tags: frozenset[str] = frozenset()
    origin: str = BUILTIN


#: every problem entry, built-ins and plug-ins
REGISTRY: Registry[ProblemEntry] = Registry("problem", ProblemEntry)


def register(
    name: str,
    factory: Factory,
    *,
    description: str = "",
    options: Mapping[str, Any] | None = None,
    objectives: Sequence[str] = (),
    analytic_front: bool = False,
    execution_options: Iterable[str] = (),
    tags: Iterable[str] = (),
    origin: str = BUILTIN,
    replace: bool = False,
) -> ProblemEntry:
    """Add ``factory`` under ``name`` and return its entry.

    ``options`` (name → default) is required when the factory takes ``**options`` and
    otherwise read from its signature. Raises ``ValueError`` if ``name`` is taken (unless
    ``replace=True``) and ``TypeError`` for a factory whose options cannot be known.
    """
    REGISTRY.check_new(name, replace=replace)
    REGISTRY.check_callable(name, factory)
    named, var_keyword = REGISTRY.signature_options(name, factory)
    if options is None:
        if var_keyword:
            raise TypeError(
                f"problem {name!r}: factory {qualname(factory)} takes **options; declare them "
                "with register(..., options={name: default})"
            )
        options = named
    execution = frozenset(execution_options)
    if not execution <= set(options):
        raise ValueError(
            f"problem {name!r}: execution options {sorted(execution - set(options))} are not "
            "among its options"
        )
    entry = ProblemEntry(
        name=name,
        factory=factory,
        description=description or first_doc_line(factory),
        options=dict(options),
        objectives=tuple(objectives),
        analytic_front=bool(analytic_front),
        execution_options=execution,
        tags=frozenset(tags),
        origin=origin,
    )
    return REGISTRY.add(entry, replace=replace)


def unregister(name: str) -> ProblemEntry:
    """Take problem ``name`` out of the registry and return its entry (``ValueError`` for an
    unknown name): for tests and plug-in authors who register one for a while."""
    return REGISTRY.remove(name)


def names() -> list[str]:
    """Registered problem names: the built-ins in registration order, then the plug-ins
    sorted (the rule of :mod:`algorithms.core.registry`)."""
    return REGISTRY.names()


def describe(name: str) -> ProblemEntry:
    """The entry for ``name``; an unknown name raises ``ValueError`` with the closest match
    and the valid names."""
    return REGISTRY.describe(name)


def get_problem(name: str, **options: Any) -> Problem:
    """A fresh pymoo ``Problem`` for ``name`` configured with ``options``.

    Raises ``ValueError`` for an unknown name or option (listing the valid ones) and for
    option values outside their allowed range, ``TypeError`` when the factory returns
    something that is not a pymoo ``Problem``.
    """
    entry = describe(name)
    unknown = sorted(set(options) - set(entry.options))
    if unknown:
        valid = ", ".join(entry.options) or "(none)"
        raise ValueError(
            f"problem {name!r} has no option(s) {', '.join(map(repr, unknown))}; valid options: {valid}"
        )
    built = entry.factory(**options)
    if not isinstance(built, Problem):
        raise TypeError(
            f"problem {name!r}: factory {qualname(entry.factory)} returned "
            f"{type(built).__name__}, not a pymoo Problem"
        )
    return built
