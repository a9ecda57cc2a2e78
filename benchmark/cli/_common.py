"""What every ``bench`` command shares: the usage error, the exit statuses, argument types."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import MISSING, Field, dataclass, fields
from pathlib import Path
from typing import Any

from ..experiments.options import ExperimentOptions

#: exit statuses: success, some runs raised (they are recorded), bad input (nothing written)
EXIT_OK, EXIT_RUN_ERRORS, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Bad input: ``main`` prints ``bench: error: <message>`` on one line and exits 2."""


#: the errors that mean bad input besides :class:`UsageError`: (module, class name). They are
#: looked up only in modules already imported (a module not imported cannot have raised its
#: error), so catching them costs no import.
INPUT_ERRORS = (
    ("benchmark.experiments.options", "ConfigError"),
    ("benchmark.plugins", "PluginError"),
    ("benchmark.store", "StoreError"),
)


def is_input_error(exc: BaseException) -> bool:
    """Whether ``exc`` is bad input (``main`` prints it on one line and exits 2) rather than
    a bug (which keeps its traceback)."""
    if isinstance(exc, UsageError):
        return True
    for module_name, class_name in INPUT_ERRORS:
        module = sys.modules.get(module_name)
        error = getattr(module, class_name, None) if module is not None else None
        if isinstance(error, type) and isinstance(exc, error):
            return True
    return False


@contextlib.contextmanager
def usage_errors() -> Iterator[None]:
    """Turn the ``ValueError`` of a validating call (whose message names the value and the
    fix) into a usage error."""
    try:
        yield
    except ValueError as exc:
        raise UsageError(str(exc)) from None


@dataclass(frozen=True)
class Command:
    """One sub-command: its parser (``configure``) and its handler side by side."""

    name: str
    help: str
    description: str
    configure: Callable[[argparse.ArgumentParser], None]
    handler: Callable[[argparse.Namespace], int]


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be >= 1")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse's ``type``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def declared_flag(f: Field[Any]) -> str:
    """The command-line flag of a declared option: its ``flag``, else ``--name-with-dashes``."""
    return str(f.metadata.get("flag", "--" + f.name.replace("_", "-")))


def shown_default(f: Field[Any]) -> str:
    """The default of a declared option as ``--help`` shows it."""
    if "default_text" in f.metadata:
        return str(f.metadata["default_text"])
    if f.default is MISSING:
        return "none"
    return repr(f.default) if isinstance(f.default, str) else str(f.default)


def add_declared_options(
    parser: argparse.ArgumentParser,
    cls: type,
    *,
    only: Sequence[str] | None = None,
    with_defaults: bool = False,
    **overrides: dict[str, Any],
) -> None:
    """One flag per declared option of the dataclass ``cls`` (those named in ``only``, in
    their declared order): its flag, metavar and help with the default, all read from the
    declaration (:mod:`algorithms.core.options`). The value is parsed as the annotation's
    ``int`` or ``float`` (else kept as text) and checked by the class that takes it, so a bad
    value gets the same message from a flag and from a file. ``with_defaults`` puts the
    declared default in the namespace, else ``None`` (= not given, the file or the class
    decides); ``overrides[name]`` replaces any ``add_argument`` keyword of one option."""
    for f in fields(cls):
        meta = f.metadata
        if "help" not in meta or not meta.get("cli", True) or (only and f.name not in only):
            continue
        kwargs: dict[str, Any] = {
            "help": f"{meta['help']} (default {shown_default(f)})",
            "metavar": meta.get("metavar"),
            "default": f.default if with_defaults and f.default is not MISSING else None,
            "dest": f.name,  # the namespace speaks the declaration's names (declared_values)
        }
        if meta.get("repeat"):
            kwargs["action"] = "append"
        else:
            kwargs["type"] = _annotated_type(f)
        kwargs |= overrides.get(f.name, {})
        parser.add_argument(declared_flag(f), *meta.get("aliases", ()), **kwargs)


def declared_values(args: argparse.Namespace, cls: type) -> dict[str, Any]:
    """The values of ``cls``'s declared options that :func:`add_declared_options` put in
    ``args``, by field name (``None`` for a flag not given, unless defaults were added)."""
    return {f.name: getattr(args, f.name) for f in fields(cls) if hasattr(args, f.name)}


def _annotated_type(f: Field[Any]) -> Callable[[str], Any]:
    """``int`` or ``float`` when the field's annotation says so (``int | None`` too)."""
    words = str(f.type).replace(" ", "").split("|")
    return int if "int" in words else float if "float" in words else str


def add_store_options(parser: argparse.ArgumentParser, name_default: str | None) -> None:
    """``--out DIR`` (a folder, as everywhere) and ``--name EXPERIMENT``, as an experiment
    declares them (:class:`~benchmark.experiments.options.ExperimentOptions`)."""
    name: dict[str, Any] = {}
    if name_default is not None:  # this command's own default
        declared = next(f for f in fields(ExperimentOptions) if f.name == "name")
        name = {
            "default": name_default,
            "help": f"{declared.metadata['help']} (default {name_default!r})",
        }
    add_declared_options(parser, ExperimentOptions, only=("out", "name"), name=name)


def check_writable_file(path: str | None, flag: str) -> None:
    """Refuse, before long work starts, a file output that cannot be created or replaced."""
    if path is None:
        return
    parent = Path(path).resolve().parent
    if not (parent.is_dir() and os.access(parent, os.W_OK)) or Path(path).is_dir():
        raise UsageError(f"{flag} {path!r} cannot be written; choose another path")
