"""What every ``bench`` command shares: the usage error, the exit statuses, argument types."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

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


def add_store_options(parser: argparse.ArgumentParser, name_default: str | None) -> None:
    """``--out DIR`` (a folder, as everywhere) and ``--name EXPERIMENT``."""
    parser.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="results folder (default: the project's results/, or $TRAJBENCH_RESULTS)",
    )
    parser.add_argument(
        "--name",
        default=name_default,
        metavar="EXPERIMENT",
        help="experiment name = subfolder of --out (default 'default')",
    )


def check_writable_file(path: str | None, flag: str) -> None:
    """Refuse, before long work starts, a file output that cannot be created or replaced."""
    if path is None:
        return
    parent = Path(path).resolve().parent
    if not (parent.is_dir() and os.access(parent, os.W_OK)) or Path(path).is_dir():
        raise UsageError(f"{flag} {path!r} cannot be written; choose another path")
