"""A name → entry registry: the one type behind the problems, the optimisers and the indicators.

Each kind keeps only what is its own: a frozen dataclass of its entries' facts, the checks
those facts must pass (an optimiser's ``pop_size``, an indicator's direction, ...) and a
``register`` function that builds an entry. A :class:`Registry` over that dataclass does the
rest in the same way for all three: it validates names, refuses a taken name unless
``replace=True``, looks entries up with closest-match errors that list the valid names, orders
the names, and reads a factory's options from its signature. Entries are stored in a
`catalogue <https://github.com/explosion/catalogue>`_ registry under the namespace
``("trajbench", <plural>)``, e.g. ``("trajbench", "problems")``.

**Ordering rule** (:meth:`Registry.names`, hence ``bench list``, the report's indicator
columns and the valid names listed in errors): the entries whose origin is ``built-in`` come
first, in the order they were registered; every other entry (a plug-in from an entry point or
a ``module:callable`` path) follows, sorted by name. The project registers its own entries in
a deliberate order (the paper's problem and optimiser first, the hypervolume first), and the
order never depends on which plug-ins were discovered or imported first. ``built-in`` is also
the default origin of each kind's ``register``, so an entry a script registers itself is
listed after the project's, in registration order. An entry replaced with ``replace=True``
keeps its place while it stays built-in.

Layering: ``problems/`` never imports ``benchmark/`` and ``algorithms/`` never imports
``problems/`` (it would drag the robot code in), so ``algorithms/`` is the one package that
all three kinds may import, and this type lives in its ``core/`` subpackage of domain-free
building blocks. It imports only the standard library and catalogue and knows nothing about
problems, optimisers or indicators; importing it still runs ``algorithms/__init__.py``.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
from collections.abc import Callable
from typing import Any, Generic, Protocol, TypeVar

import catalogue

__all__ = ["BUILTIN", "WARM_UP", "Entry", "Registry", "first_doc_line", "qualname"]

#: the origin of the project's own entries (and of any registered without an origin)
BUILTIN = "built-in"

#: the tag of an optimiser that pays a one-time cost on first use in a process (AGE-MOEA's
#: numba compilation): the benchmark runs it once on a stand-in before its first timed run
WARM_UP = "warm-up"


class Entry(Protocol):
    """What a registry needs of an entry: its name and where it came from."""

    @property
    def name(self) -> str: ...

    @property
    def origin(self) -> str: ...


E = TypeVar("E", bound=Entry)


class Registry(Generic[E]):
    """Entries of one kind (``kind``, e.g. ``"problem"``; ``plural`` defaults to
    ``kind + "s"``), each an instance of the frozen dataclass ``entry_type``.

    Entries are stored in catalogue under ``(namespace, plural, name)``; the namespace is
    ``trajbench`` for the project's kinds.
    """

    def __init__(
        self,
        kind: str,
        entry_type: type[E],
        *,
        plural: str | None = None,
        namespace: str = "trajbench",
        builtins: Callable[[], None] | None = None,
    ) -> None:
        if not dataclasses.is_dataclass(entry_type):
            raise TypeError(f"{kind} registry: entry type {entry_type!r} is not a dataclass")
        self.kind: str = kind
        self.plural: str = plural or f"{kind}s"
        self.entry_type: type[E] = entry_type
        self._store: catalogue.Registry = catalogue.create(namespace, self.plural)
        # registered on first use, not on import: importing a package that holds a registry
        # (or the core beside it) registers nothing
        self._builtins: Callable[[], None] | None = builtins

    def register_later(self, builtins: Callable[[], None]) -> None:
        """Register the built-in entries with ``builtins()`` when the registry is first read or
        added to, not now (set by the module that defines them, so the registry's own module
        need not import it)."""
        self._builtins = builtins

    def _load(self) -> None:
        """Register the built-in entries, once, before the registry is first read or added to
        (before a plug-in, so a clash names the plug-in)."""
        builtins, self._builtins = self._builtins, None
        if builtins is not None:
            builtins()

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, {self.entry_type.__name__}, {len(self)} entries)"

    def __contains__(self, name: object) -> bool:
        self._load()
        return isinstance(name, str) and name in self._store

    def __len__(self) -> int:
        self._load()
        return len(self._store.get_all())

    def check_new(self, name: object, *, replace: bool = False) -> None:
        """Refuse ``name`` unless it is a non-empty string without outer spaces that is free
        (or ``replace``): ``ValueError`` naming the rule, or the holder's origin and the
        remedy."""
        self._load()
        if not isinstance(name, str) or not name or name != name.strip():
            raise ValueError(
                f"{self.kind} name {name!r} must be a non-empty string without outer spaces"
            )
        if name in self and not replace:
            raise ValueError(
                f"{self.kind} {name!r} is already registered ({self.describe(name).origin}); "
                "pass replace=True to replace it or choose another name"
            )

    def check_callable(self, name: str, obj: object, role: str = "factory") -> None:
        """``TypeError`` unless ``obj`` (the entry's ``role``) is callable."""
        if not callable(obj):
            raise TypeError(f"{self.kind} {name!r}: {role} {obj!r} is not callable")

    def add(self, entry: E, *, replace: bool = False) -> E:
        """Store ``entry`` under its name (after :meth:`check_new`) and return it."""
        if not isinstance(entry, self.entry_type):
            raise TypeError(
                f"{self.kind} registry holds {self.entry_type.__name__} entries, "
                f"not {type(entry).__name__}"
            )
        self.check_new(entry.name, replace=replace)  # loads the built-ins first
        self._store.register(entry.name, func=entry)
        return entry

    def remove(self, name: str) -> E:
        """Take entry ``name`` out and return it (``ValueError`` for an unknown name, as
        :meth:`describe`): for tests and plug-in authors who register an entry for a while."""
        entry = self.describe(name)
        catalogue._remove((*self._store.namespace, name))
        return entry

    def names(self) -> list[str]:
        """Every registered name: built-ins in registration order, then the others sorted
        (the module's ordering rule)."""
        return list(self.entries())

    def entries(self) -> dict[str, E]:
        """Every entry by name, in the order of :meth:`names`."""
        self._load()
        stored: dict[str, E] = self._store.get_all()
        builtin = [n for n, e in stored.items() if e.origin == BUILTIN]
        others = sorted(n for n, e in stored.items() if e.origin != BUILTIN)
        return {n: stored[n] for n in builtin + others}

    def describe(self, name: str) -> E:
        """The entry for ``name``; an unknown name raises ``ValueError`` with the closest
        matches and the valid names."""
        if name not in self:
            valid = self.names()
            close = difflib.get_close_matches(str(name), valid, n=3)
            hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
            raise ValueError(
                f"unknown {self.kind} {name!r}.{hint} Valid {self.plural}: {', '.join(valid)}"
            )
        entry: E = self._store.get(name)
        return entry

    def signature_options(
        self, name: str, factory: Callable[..., Any]
    ) -> tuple[dict[str, Any], bool]:
        """The options a factory declares in its signature (every parameter usable as a
        keyword, mapped to its default, in signature order) and whether it also takes
        ``**options``; ``*args`` is ignored.

        Raises ``TypeError`` for a signature that cannot be read and for a parameter that is
        positional-only or has no default (trajbench passes every option by keyword and a
        factory must build with none).
        """
        try:
            params = inspect.signature(factory).parameters.values()
        except (TypeError, ValueError):
            raise TypeError(
                f"{self.kind} {name!r}: factory {factory!r} has no inspectable signature"
            ) from None
        options, var_keyword = {}, False
        for p in params:
            if p.kind is p.VAR_KEYWORD:
                var_keyword = True
            elif p.kind is p.VAR_POSITIONAL:
                continue
            elif p.kind is p.POSITIONAL_ONLY or p.default is p.empty:
                raise TypeError(
                    f"{self.kind} {name!r}: factory {qualname(factory)} parameter {p.name!r} "
                    "must be usable as a keyword and have a default"
                )
            else:
                options[p.name] = p.default
        return options, var_keyword


def qualname(obj: Any) -> str:
    """``module.qualified.name`` of a function or class (its ``repr`` when it has none), for
    messages that must say which code is meant."""
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', repr(obj))}"


def first_doc_line(obj: Any) -> str:
    """The first line of ``obj``'s docstring, ``""`` without one: an entry's default
    description."""
    doc = (inspect.getdoc(obj) or "").strip()
    return doc.splitlines()[0] if doc else ""
