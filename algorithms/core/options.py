"""Options declared once, on the fields of frozen configuration dataclasses.

Each option is a dataclass field whose *metadata* holds its rule and its help; its type is the
field's annotation and its default the field's default. From that one declaration come the
validation (:func:`check`, with a message that names the value, the allowed range and what to
do), the keys of an experiment file and the command-line flags with their defaults in
``--help`` (:mod:`benchmark.cli._common`)::

    @dataclass(frozen=True)
    class Settings:
        n_steps: int = field(default=400, metadata={"help": "time steps N", "int": (4, 10**6)})

        def __post_init__(self) -> None:
            check(self)

Metadata keys (any other key is refused, so a misspelt one fails at the first construction):

``help``
    what the option means, with its unit (required).
``int``: ``(lo, hi)``
    an integer (NumPy's too, never ``bool``) in ``[lo, hi]``.
``number``: ``(lo, hi)``
    a finite real number in ``[lo, hi]``; either bound may be ``None`` (unbounded).
``above``: ``x``
    with ``number``: also ``> x`` (an open lower bound, e.g. a positive gain).
``choices``: ``(a, b, ...)``
    one of these values.
``bool``: ``True``
    ``True`` or ``False``.
``none``: ``True``
    ``None`` is allowed too (it means what the help says).
``remedy``
    what to do, appended to the error message (e.g. "the paper uses 2.05").
``default_text``
    how ``--help`` shows the default when the field's default is not the value used (``None``
    resolved later), e.g. ``"20000, or the preset's"``.
``flag``, ``aliases``, ``metavar``, ``repeat``, ``cli``
    the command-line spelling (default ``--name-with-dashes``), other spellings of it, its
    metavar, ``action="append"``, and ``cli=False`` for a field with no flag; ``file=False`` keeps a field out of the
    experiment file's keys.

Why dataclass field metadata, and not attrs or pydantic: the configurations are frozen
dataclasses whose ``asdict`` feeds the run keys and whose ``dataclasses.replace`` users call,
so staying a dataclass keeps both exactly as they were; metadata is the standard library's own
place for per-field facts, adds no dependency and costs no import, which lets the command line
read the declarations of ``bench run`` and ``python -m studies reproduce`` without importing the
optimisers (pydantic alone takes longer to import than the whole ``bench --help`` budget, and
either library would give the project a second way of writing a configuration class). The
metadata is a plain mapping rather than an object of this module so that a declaring module
need not import this one: importing ``algorithms.core`` runs ``algorithms/__init__.py``, which
imports pymoo.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Iterator, Mapping
from typing import Any

__all__ = ["KEYS", "check", "check_value", "declared", "document", "rule"]

#: every metadata key a declaration may use (see the module docstring)
KEYS = frozenset(
    {
        "help",
        "int",
        "number",
        "above",
        "choices",
        "bool",
        "none",
        "remedy",
        "default_text",
        "flag",
        "aliases",
        "metavar",
        "repeat",
        "cli",
        "file",
    }
)


def declared(cls_or_obj: Any) -> Iterator[dataclasses.Field[Any]]:
    """The declared options of a dataclass (its fields with a ``help``), in field order.
    Raises ``TypeError`` for a declaration with an unknown metadata key."""
    for f in dataclasses.fields(cls_or_obj):
        if "help" not in f.metadata:
            continue
        unknown = sorted(set(f.metadata) - KEYS)
        if unknown:
            raise TypeError(
                f"option {f.name!r} of {getattr(cls_or_obj, '__name__', type(cls_or_obj).__name__)}"
                f" has unknown metadata key(s) {', '.join(unknown)}; known: {', '.join(sorted(KEYS))}"
            )
        yield f


def document(cls: type) -> type:
    """Class decorator: append an *Attributes* section, written from the declarations (help,
    rule and default of each option), to the class docstring, for ``help()`` and the API
    reference."""
    lines = ["", "Attributes", "----------"]
    for f in declared(cls):
        default = f.metadata.get("default_text", repr(f.default))
        lines += [
            f"{f.name}:",
            f"    {f.metadata['help']} ({rule(f.metadata)}; default {default}).",
        ]
    cls.__doc__ = (
        (cls.__doc__ or "").rstrip()
        + "\n"
        + "\n".join(f"    {line}" if line else "" for line in lines)
        + "\n"
    )
    return cls


def rule(meta: Mapping[str, Any], *, with_none: bool = True) -> str:
    """The declared rule in words: "an integer in [1, 10000]", "a finite number > 0", ...;
    ``with_none=False`` leaves out "or None" (said of a value that is not None, "None" would
    read as a remedy: on the command line it means "leave the flag out")."""
    text = ""
    if "int" in meta:
        lo, hi = meta["int"]
        text = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"
    elif "number" in meta or "above" in meta:
        lo, hi = meta.get("number", (None, None))
        parts = [f"> {meta['above']:g}"] if "above" in meta else []
        parts += [f">= {lo:g}"] if lo is not None else []
        parts += [f"<= {hi:g}"] if hi is not None else []
        text = "a finite number" + (" " + " and ".join(parts) if parts else "")
    elif "choices" in meta:
        text = "one of " + ", ".join(map(repr, meta["choices"]))
    elif meta.get("bool"):
        text = "True or False"
    if meta.get("none") and with_none:
        text = f"{text} or None" if text else "None"
    return text or "any value"


def check_value(name: str, value: Any, meta: Mapping[str, Any]) -> Any:
    """``value`` if it obeys the declared rule ``meta`` (an integer as a Python ``int``), else a
    ``ValueError`` naming the option, the value, the rule and the remedy."""
    if value is None and meta.get("none"):
        return None
    problem = _problem(value, meta)
    if problem is None:
        return int(value) if "int" in meta else value
    remedy = f"; {meta['remedy']}" if "remedy" in meta else ""
    raise ValueError(
        f"{name}={value!r} {problem}; it must be {rule(meta, with_none=False)}{remedy}"
    )


def check_int(
    name: str, value: Any, low: int = 1, high: int | None = None, remedy: str = ""
) -> int:
    """``value`` as an ``int`` if it is an integer (NumPy's too, never ``bool``) in
    ``[low, high]`` (``high=None``: unbounded), else the ``ValueError`` of
    :func:`check_value` ("n=0 is out of range; it must be an integer >= 1; remedy"): every
    count an option or an argument takes is checked here."""
    meta: dict[str, Any] = {"int": (low, high)}
    if remedy:
        meta["remedy"] = remedy
    return int(check_value(name, value, meta))


def check(obj: Any, skip: tuple[str, ...] = ()) -> None:
    """Check every declared option of the dataclass instance ``obj`` (but those in ``skip``);
    the first that breaks its rule raises ``ValueError``."""
    for f in declared(obj):
        if f.name not in skip:
            check_value(f.name, getattr(obj, f.name), f.metadata)


def _problem(value: Any, meta: Mapping[str, Any]) -> str | None:
    """What is wrong with ``value`` under ``meta`` ("is out of range", ...), or ``None``."""
    if "int" in meta:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            return "is not an integer"
        lo, hi = meta["int"]
        return None if lo <= value and (hi is None or value <= hi) else "is out of range"
    if "number" in meta or "above" in meta:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return "is not a number"
        if not math.isfinite(value):
            return "is not finite"
        lo, hi = meta.get("number", (None, None))
        above = meta.get("above")
        inside = (
            (lo is None or value >= lo)
            and (hi is None or value <= hi)
            and (above is None or value > above)
        )
        return None if inside else "is out of range"
    if "choices" in meta:
        return None if _is_one_of(value, meta["choices"]) else "is not allowed"
    if meta.get("bool"):
        return None if isinstance(value, bool) else "is not a boolean"
    return None


def _is_one_of(value: Any, choices: tuple[Any, ...]) -> bool:
    """``value in choices`` with matching types (``True`` is not ``1``)."""
    return any(type(value) is type(c) and value == c for c in choices)
