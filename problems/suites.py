"""The ZDT and DTLZ test suites as registry entries (:func:`suite_entries`).

Each factory takes keyword options only, raises ``ValueError`` for out-of-range values and
returns a fresh problem of :mod:`problems._suite_problems`: pymoo's own ZDT/DTLZ class (its
vectorised ``_evaluate`` unchanged, every objective minimised) with a Pareto front computed
locally, without any file or network access (that module says how). The factories import
those classes when they are called, so registering the suites (and ``bench list``) imports
neither pymoo's problems nor SciPy.

The problem classes and :func:`default_front_size` stay reachable here
(``problems.suites.ZDT1``), loaded on first use (PEP 562).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from pymoo.core.problem import Problem

    from ._suite_problems import default_front_size

__all__ = ["MAX_N_OBJ", "MAX_N_VAR", "default_front_size", "suite_entries"]

Factory = Callable[..., "Problem"]
Entry = tuple[str, Factory, str, dict[str, Any]]

#: Largest number of decision variables a factory accepts.
MAX_N_VAR = 10_000
#: Largest number of objectives a DTLZ factory accepts.
MAX_N_OBJ = 15

#: names of :mod:`problems._suite_problems` reachable from here, loaded on first use
_LAZY = frozenset(
    {"MAX_FRONT_POINTS", "default_front_size"}
    | {f"ZDT{i}" for i in (1, 2, 3, 4, 6)}
    | {f"DTLZ{i}" for i in range(1, 8)}
)


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module("._suite_problems", __package__), name)
    globals()[name] = value
    return value


# --------------------------------------------------------------------------------------------
# factories


def _zdt_factory(name: str, default_n_var: int) -> Factory:
    def factory(*, n_var: int = default_n_var) -> Problem:
        from . import _suite_problems as impl

        cls = getattr(impl, name.upper())
        return cls(n_var=impl.check_int("n_var", n_var, 2, MAX_N_VAR))

    factory.__name__ = f"make_{name}"
    factory.__qualname__ = factory.__name__
    factory.__doc__ = (
        f"{name.upper()} with ``n_var`` decision variables (integer in [2, {MAX_N_VAR}], "
        f"default {default_n_var}); 2 minimised objectives."
    )
    return factory


def _dtlz_factory(name: str, k: int) -> Factory:
    def factory(*, n_var: int | None = None, n_obj: int = 3) -> Problem:
        from . import _suite_problems as impl

        m = impl.check_int("n_obj", n_obj, 2, MAX_N_OBJ)
        if n_var is None:
            nv = m + k - 1
        else:
            why = f" (n_var >= n_obj = {m}, i.e. at least one distance variable)"
            nv = impl.check_int("n_var", n_var, m, MAX_N_VAR, why)
        cls = getattr(impl, name.upper())
        return cls(n_var=nv, n_obj=m)

    factory.__name__ = f"make_{name}"
    factory.__qualname__ = factory.__name__
    factory.__doc__ = (
        f"{name.upper()} with ``n_obj`` minimised objectives (integer in [2, {MAX_N_OBJ}], "
        f"default 3) and ``n_var`` decision variables (integer in [n_obj, {MAX_N_VAR}]; "
        f"default n_obj + {k - 1}, i.e. k = {k} distance variables)."
    )
    return factory


def suite_entries() -> list[Entry]:
    """The ZDT and DTLZ problems as ``(name, factory, description, options)`` tuples.

    Names are ``zdt1, zdt2, zdt3, zdt4, zdt6, dtlz1, ..., dtlz7``. ``factory(**options)``
    takes keyword options only and returns a fresh pymoo ``Problem`` whose ``evaluate`` maps
    ``(n, n_var)`` decision vectors to ``(n, n_obj)`` minimised objectives and whose
    ``pareto_front(n_pareto_points=...)`` is computed locally (``(N, n_obj)``). ``options``
    maps every option name to its default: ``n_var`` for ZDT (pymoo's default: 30, or 10 for
    ZDT4 and ZDT6); ``n_var`` and ``n_obj`` for DTLZ, where the listed ``n_var`` is the one for
    3 objectives and an omitted ``n_var`` means ``n_obj + k - 1`` (k = 5 for DTLZ1, 10 for
    DTLZ2-6, 20 for DTLZ7). Out-of-range values raise ``ValueError`` naming the option, the
    value and the allowed range.
    """
    zdt: list[tuple[str, int, str]] = [
        ("zdt1", 30, "convex connected front f2 = 1 - sqrt(f1)"),
        ("zdt2", 30, "concave connected front f2 = 1 - f1^2"),
        ("zdt3", 30, "front of five disconnected pieces"),
        ("zdt4", 10, "multimodal (many local fronts), front f2 = 1 - sqrt(f1)"),
        ("zdt6", 10, "non-uniform density, concave front f2 = 1 - f1^2, f1 >= 0.2808"),
    ]
    dtlz: list[tuple[str, int, str]] = [
        ("dtlz1", 5, "multimodal, linear front sum(f) = 0.5"),
        ("dtlz2", 10, "spherical front |f| = 1"),
        ("dtlz3", 10, "multimodal, spherical front |f| = 1"),
        ("dtlz4", 10, "biased density (alpha = 100), spherical front |f| = 1"),
        ("dtlz5", 10, "degenerate front: a curve on the unit sphere"),
        ("dtlz6", 10, "hard-to-converge g, degenerate curve front as DTLZ5"),
        ("dtlz7", 20, "front of 2^(M-1) disconnected pieces"),
    ]
    entries: list[Entry] = []
    for name, n_var, text in zdt:
        description = f"{name.upper()}: 2 objectives, {text}"
        entries.append((name, _zdt_factory(name, n_var), description, {"n_var": n_var}))
    for name, k, text in dtlz:
        description = f"{name.upper()}: scalable (n_obj, n_var = n_obj + {k - 1}), {text}"
        options = {"n_var": 3 + k - 1, "n_obj": 3}
        entries.append((name, _dtlz_factory(name, k), description, options))
    return entries
