"""Name → factory registry of optimisers.

The store is a `catalogue <https://github.com/explosion/catalogue>`_ registry (the same type
holds the problems and the indicators); this module adds what an optimiser entry must
satisfy. A factory is a plain function or class whose keyword-usable parameters, all with
defaults, are the entry's options, ``pop_size`` among them: ``def make(pop_size=100, eta=20)``
works, and so does a pymoo algorithm class. It returns a fresh pymoo ``Algorithm`` ready for
``pymoo.optimize.minimize(problem, algorithm, ("n_eval", B), seed=s)``.

Plug-ins (entry points of the group ``trajbench.algorithms``, ``module:callable`` paths) are
loaded by the benchmark layer (``benchmark.plugins``), which registers them here with their
origin; this package imports nothing outside pymoo and NumPy.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import catalogue
from pymoo.core.algorithm import Algorithm

Factory = Callable[..., Algorithm]
BUILTIN = "built-in"

_STORE = catalogue.create("trajbench", "algorithms")


@dataclass(frozen=True)
class AlgorithmEntry:
    """A registered optimiser and its facts.

    ``options`` maps every option name to its default (from the factory's signature);
    ``execution_options`` are options that change how, not what, is computed (not hashed into
    run keys); ``tags`` are labels such as ``paper-scale`` (skipped by default sweeps);
    ``origin`` is ``built-in``, or where a plug-in came from.
    """

    name: str
    factory: Factory
    description: str
    constraints: str = "not stated"
    options: Mapping[str, Any] = field(default_factory=dict)
    execution_options: frozenset[str] = frozenset()
    tags: frozenset[str] = frozenset()
    origin: str = BUILTIN


def _signature_options(name: str, factory: Callable[..., Any]) -> dict[str, Any]:
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        raise TypeError(
            f"algorithm {name!r}: factory {factory!r} has no inspectable signature"
        ) from None
    options = {}
    for p in params:
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue  # pymoo's classes pass **kwargs on; only named parameters are options
        if p.kind is p.POSITIONAL_ONLY or p.default is p.empty:
            raise TypeError(
                f"algorithm {name!r}: factory {_qualname(factory)} parameter {p.name!r} must be "
                "usable as a keyword and have a default"
            )
        options[p.name] = p.default
    return options


def _qualname(obj: Any) -> str:
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"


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
) -> AlgorithmEntry:
    """Add ``factory`` under ``name`` and return its entry.

    Raises ``ValueError`` if ``name`` is taken (unless ``replace=True``) or malformed, and
    ``TypeError`` if the factory is not callable, lacks a ``pop_size`` parameter or has a
    parameter that cannot be passed by keyword with a default.
    """
    if not isinstance(name, str) or not name or name != name.strip():
        raise ValueError(f"algorithm name {name!r} must be a non-empty string without outer spaces")
    if name in _STORE and not replace:
        held = describe(name)
        raise ValueError(
            f"algorithm {name!r} is already registered ({held.origin}); pass replace=True "
            "to replace it or choose another name"
        )
    if not callable(factory):
        raise TypeError(f"algorithm {name!r}: factory {factory!r} is not callable")
    options = _signature_options(name, factory)
    if "pop_size" not in options:
        raise TypeError(
            f"algorithm {name!r}: factory {_qualname(factory)} has no pop_size parameter; "
            "trajbench sets the population through it"
        )
    default_pop = options["pop_size"]
    if isinstance(default_pop, bool) or not isinstance(default_pop, int) or default_pop < 2:
        raise TypeError(
            f"algorithm {name!r}: factory {_qualname(factory)} has pop_size={default_pop!r} as "
            "its default; it must be an integer >= 2 (the population when none is given)"
        )
    execution = frozenset(execution_options)
    if not execution <= set(options):
        raise ValueError(
            f"algorithm {name!r}: execution options {sorted(execution - set(options))} are not "
            f"parameters of the factory"
        )
    entry = AlgorithmEntry(
        name=name,
        factory=factory,
        description=description or _first_doc_line(factory),
        constraints=constraints,
        options=options,
        execution_options=execution,
        tags=frozenset(tags),
        origin=origin,
    )
    _STORE.register(name, func=entry)
    return entry


def _first_doc_line(obj: Any) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def names() -> list[str]:
    """Registered algorithm names, sorted."""
    return sorted(_STORE.get_all())


def describe(name: str) -> AlgorithmEntry:
    """The entry for ``name``; an unknown name raises ``ValueError`` with the closest match
    and the valid names."""
    if name not in _STORE:
        valid = names()
        close = difflib.get_close_matches(str(name), valid, n=3)
        hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
        raise ValueError(f"unknown algorithm {name!r}.{hint} Valid algorithms: {', '.join(valid)}")
    entry: AlgorithmEntry = _STORE.get(name)
    return entry


def create(name: str, **options: Any) -> Algorithm:
    """A fresh pymoo algorithm ``name`` configured with ``options``.

    Raises ``ValueError`` for an unknown name or option (listing the valid ones), for option
    values outside their allowed range, and ``TypeError`` when the factory returns something
    that is not a pymoo ``Algorithm``.
    """
    entry = describe(name)
    unknown = sorted(set(options) - set(entry.options))
    if unknown:
        raise ValueError(
            f"algorithm {name!r} has no option(s) {', '.join(map(repr, unknown))}; "
            f"valid options: {', '.join(entry.options) or '(none)'}"
        )
    built = entry.factory(**options)
    if not isinstance(built, Algorithm):
        raise TypeError(
            f"algorithm {name!r}: factory {_qualname(entry.factory)} returned "
            f"{type(built).__name__}, not a pymoo Algorithm"
        )
    return built
