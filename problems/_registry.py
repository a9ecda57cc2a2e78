"""Name → factory registry of benchmark problems.

The store is a `catalogue <https://github.com/explosion/catalogue>`_ registry (the same type
holds the optimisers and the indicators); this module adds what a problem entry must satisfy.
A factory takes keyword options and returns a pymoo ``Problem``. Its options are read from
its signature (keyword-usable parameters with defaults); a factory taking ``**options``
declares them explicitly with ``options={name: default}``. Entries carry the facts the
benchmark needs instead of name checks: objective labels and units, whether the problem has
an analytic Pareto front, which options only change how it is computed, tags.

Plug-ins (entry points of the group ``trajbench.problems``, ``module:callable`` paths) are
loaded by the benchmark layer (``benchmark.plugins``), which registers them here with their
origin; this package never imports the benchmark.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import catalogue
from pymoo.core.problem import Problem

Factory = Callable[..., Problem]
BUILTIN = "built-in"

_STORE = catalogue.create("trajbench", "problems")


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


def _qualname(obj: Any) -> str:
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"


def _signature_options(name: str, factory: Callable[..., Any]) -> tuple[dict[str, Any], bool]:
    """(named options with defaults, whether the factory also takes ``**options``)."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        raise TypeError(
            f"problem {name!r}: factory {factory!r} has no inspectable signature"
        ) from None
    options, var_keyword = {}, False
    for p in params:
        if p.kind is p.VAR_KEYWORD:
            var_keyword = True
        elif p.kind is p.VAR_POSITIONAL:
            continue
        elif p.kind is p.POSITIONAL_ONLY or p.default is p.empty:
            raise TypeError(
                f"problem {name!r}: factory {_qualname(factory)} parameter {p.name!r} must be "
                "usable as a keyword and have a default"
            )
        else:
            options[p.name] = p.default
    return options, var_keyword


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
    if not isinstance(name, str) or not name or name != name.strip():
        raise ValueError(f"problem name {name!r} must be a non-empty string without outer spaces")
    if name in _STORE and not replace:
        raise ValueError(
            f"problem {name!r} is already registered ({describe(name).origin}); pass "
            "replace=True to replace it or choose another name"
        )
    if not callable(factory):
        raise TypeError(f"problem {name!r}: factory {factory!r} is not callable")
    named, var_keyword = _signature_options(name, factory)
    if options is None:
        if var_keyword:
            raise TypeError(
                f"problem {name!r}: factory {_qualname(factory)} takes **options; declare them "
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
        description=description or _first_doc_line(factory),
        options=dict(options),
        objectives=tuple(objectives),
        analytic_front=bool(analytic_front),
        execution_options=execution,
        tags=frozenset(tags),
        origin=origin,
    )
    _STORE.register(name, func=entry)
    return entry


def _first_doc_line(obj: Any) -> str:
    doc = (inspect.getdoc(obj) or "").strip()
    return doc.splitlines()[0] if doc else ""


def names() -> list[str]:
    """Registered problem names, sorted."""
    return sorted(_STORE.get_all())


def describe(name: str) -> ProblemEntry:
    """The entry for ``name``; an unknown name raises ``ValueError`` with the closest match
    and the valid names."""
    if name not in _STORE:
        valid = names()
        close = difflib.get_close_matches(str(name), valid, n=3)
        hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
        raise ValueError(f"unknown problem {name!r}.{hint} Valid problems: {', '.join(valid)}")
    entry: ProblemEntry = _STORE.get(name)
    return entry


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
            f"problem {name!r}: factory {_qualname(entry.factory)} returned "
            f"{type(built).__name__}, not a pymoo Problem"
        )
    return built
