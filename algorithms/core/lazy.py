"""Names a module exports but imports on first use (PEP 562's module ``__getattr__``).

The optimiser and suite packages export classes whose modules import pymoo, moocore or CasADi;
reading the registries (``bench list``, option checks) must not pay for those imports. A
module lists what it exports this way once::

    __getattr__, __dir__ = lazy_exports(__name__, {"SMPSO": ".algorithm"}, __all__)

and names the same imports under ``if TYPE_CHECKING:`` for the type checker.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable, Mapping
from typing import Any


def lazy_exports(
    module: str, names: Mapping[str, str], exported: Iterable[str] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of the module named ``module``: ``names`` maps an
    exported name to the module that defines it (relative to the module's package, e.g.
    ``".algorithm"``, or absolute); the first look-up imports it and binds it in the
    module, so later look-ups skip the hook. ``__dir__`` lists the module's names and
    ``exported`` (its ``__all__``)."""
    owner = sys.modules[module]
    listed = set(exported)

    def __getattr__(name: str) -> Any:
        where = names.get(name)
        if where is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where, owner.__package__), name)
        setattr(owner, name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(owner)) | listed)

    return __getattr__, __dir__
