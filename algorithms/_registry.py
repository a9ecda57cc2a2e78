"""Name → factory registry of optimisers.

The store, :data:`REGISTRY`, is a :class:`~algorithms.core.registry.Registry` (the type that
also holds the problems and the indicators, on catalogue: it validates and orders names and
refuses duplicates); this module adds what an optimiser entry must satisfy. A factory is a
plain function or class whose keyword-usable parameters, all with defaults, are the entry's
options, ``pop_size`` among them: ``def make(pop_size=100, eta=20)`` works, and so does a
pymoo algorithm class. It returns a fresh pymoo ``Algorithm`` ready for
``pymoo.optimize.minimize(problem, algorithm, ("n_eval", B), seed=s)``.

Plug-ins (entry points of the group ``trajbench.algorithms``, ``module:callable`` paths) are
loaded by the benchmark layer (``benchmark.plugins``), which registers them here with their
origin. Layering: this package imports nothing outside pymoo, NumPy and catalogue; in
particular never ``problems`` or ``benchmark``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .core.registry import BUILTIN, Registry, first_doc_line, qualname
from .population import check_pop_size

if TYPE_CHECKING:
    from pymoo.core.algorithm import Algorithm

Factory = Callable[..., "Algorithm"]


@dataclass(frozen=True)
class AlgorithmEntry:
    """A registered optimiser and its facts.

    ``options`` maps every option name to its default (from the factory's signature);
    ``execution_options`` are options that change how, not what, is computed (not hashed into
    run keys); ``tags`` are labels such as ``paper-scale`` (skipped by default sweeps);
    ``origin`` is ``built-in``, or where a plug-in came from. ``reference`` is the factory
    of the pymoo flow an array-native entry reproduces (same options, same runs for the same
    seed; tested), or None when the entry is its own reference.
    """

    name: str
    factory: Factory
    description: str
    constraints: str = "not stated"
    options: Mapping[str, Any] = field(default_factory=dict)
    execution_options: frozenset[str] = frozenset()
    tags: frozenset[str] = frozenset()
    origin: str = BUILTIN
    reference: Factory | None = None


#: every optimiser entry, built-ins and plug-ins; the built-ins are registered when the
#: registry is first read (:mod:`._builtins` says how), so importing ``algorithms`` (or
#: ``algorithms.core``) registers nothing
REGISTRY: Registry[AlgorithmEntry] = Registry("algorithm", AlgorithmEntry)


def register(
    name: str,
    factory: Factory,
    *,
    description: str = "",
    constraints: str = "not stated",
    tags: Iterable[str] = (),
    execution_options: Iterable[str] = (),
    origin: str = BUILTIN,
    replace: bool = False,
    reference: Factory | None = None,
) -> AlgorithmEntry:
    """Add ``factory`` under ``name`` and return its entry.

    Raises ``ValueError`` if ``name`` is taken (unless ``replace=True``) or malformed, and
    ``TypeError`` if the factory is not callable, lacks a ``pop_size`` parameter or has a
    parameter that cannot be passed by keyword with a default.
    """
    REGISTRY.check_new(name, replace=replace)
    REGISTRY.check_callable(name, factory)
    # pymoo's classes pass **kwargs on to their base; only named parameters are options
    options, _ = REGISTRY.signature_options(name, factory)
    if "pop_size" not in options:
        raise TypeError(
            f"algorithm {name!r}: factory {qualname(factory)} has no pop_size parameter; "
            "trajbench sets the population through it"
        )
    try:  # the default is the population used when none is given: the one pop_size rule
        check_pop_size(options["pop_size"])
    except ValueError as exc:
        raise TypeError(
            f"algorithm {name!r}: factory {qualname(factory)} has a bad pop_size default: {exc}"
        ) from None
    execution = frozenset(execution_options)
    if not execution <= set(options):
        raise ValueError(
            f"algorithm {name!r}: execution options {sorted(execution - set(options))} are not "
            f"parameters of the factory"
        )
    entry = AlgorithmEntry(
        name=name,
        factory=factory,
        description=description or first_doc_line(factory),
        constraints=constraints,
        options=options,
        execution_options=execution,
        tags=frozenset(tags),
        origin=origin,
        reference=reference,
    )
    return REGISTRY.add(entry, replace=replace)


def unregister(name: str) -> AlgorithmEntry:
    """Take optimiser ``name`` out of the registry and return its entry (``ValueError`` for an
    unknown name): for tests and plug-in authors who register one for a while."""
    return REGISTRY.remove(name)


def names() -> list[str]:
    """Registered algorithm names: the built-ins in registration order, then the plug-ins
    sorted (the rule of :mod:`algorithms.core.registry`)."""
    return REGISTRY.names()


def describe(name: str) -> AlgorithmEntry:
    """The entry for ``name``; an unknown name raises ``ValueError`` with the closest match
    and the valid names."""
    return REGISTRY.describe(name)


def create(name: str, **options: Any) -> Algorithm:
    """A fresh pymoo algorithm ``name`` configured with ``options``.

    Raises ``ValueError`` for an unknown name or option (listing the valid ones), for option
    values outside their allowed range, and ``TypeError`` when the factory returns something
    that is not a pymoo ``Algorithm``.
    """
    return _build(describe(name), options, reference=False)


def create_reference(name: str, **options: Any) -> Algorithm:
    """The reference implementation of ``name`` with ``options``: pymoo's own flow for an
    entry that is computed on arrays (its runs equal this one's for the same seed), else the
    same algorithm :func:`create` builds. ``bench overhead --reference`` and the equality
    tests use it; the errors are :func:`create`'s."""
    return _build(describe(name), options, reference=True)


def _build(entry: AlgorithmEntry, options: Mapping[str, Any], *, reference: bool) -> Algorithm:
    name = entry.name
    unknown = sorted(set(options) - set(entry.options))
    if unknown:
        raise ValueError(
            f"algorithm {name!r} has no option(s) {', '.join(map(repr, unknown))}; "
            f"valid options: {', '.join(entry.options) or '(none)'}"
        )
    if reference and entry.reference is not None:
        # the reference takes the same options; it gets the factory's defaults for those not given
        factory, built = entry.reference, entry.reference(**{**entry.options, **options})
    else:
        factory, built = entry.factory, entry.factory(**options)
    from pymoo.core.algorithm import Algorithm  # here: reading the registry imports no pymoo

    if not isinstance(built, Algorithm):
        raise TypeError(
            f"algorithm {name!r}: factory {qualname(factory)} returned "
            f"{type(built).__name__}, not a pymoo Algorithm"
        )
    return built
