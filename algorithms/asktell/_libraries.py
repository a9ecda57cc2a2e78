"""Importing an optional outside library with a message that says what to install."""

from __future__ import annotations

import importlib
from types import ModuleType


class OutsideLibraryMissing(ImportError):
    """An optional optimiser library is not installed; the message says what to install."""


def require(module: str, who: str) -> ModuleType:
    """``import module`` for the optimiser ``who``, or :class:`OutsideLibraryMissing`."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise OutsideLibraryMissing(
            f"the {who} optimiser needs {module}, which is not installed: "
            f"pip install 'trajbench[outside]' (or pip install {module})"
        ) from None


def version_of(module: ModuleType) -> str:
    """``"name version"`` of an imported library, as runs record it."""
    return f"{module.__name__} {getattr(module, '__version__', 'unknown')}"
