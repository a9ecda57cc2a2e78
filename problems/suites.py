"""pymoo's test problems as registry entries (:func:`suite_entries`) and the suites of them
(:func:`suite_definitions`): ZDT, DTLZ, WFG and the constrained MW, DAS-CMOP and (D)C-DTLZ.

Each factory takes keyword options only, raises ``ValueError`` for out-of-range values and
returns a fresh problem of :mod:`problems._suite_problems` (ZDT, DTLZ) or
:mod:`problems._pymoo_problems` (the others): pymoo's own class (its vectorised ``_evaluate``
unchanged, every objective minimised) whose Pareto front, where it has one (:data:`HAS_FRONT`),
is computed locally, without any file or network access (those modules say how). The
factories import those classes when they are called, so registering the problems and suites
(and ``bench list``) imports neither pymoo's problems nor SciPy.

The problem classes and :func:`default_front_size` stay reachable here
(``problems.suites.ZDT1``), loaded on first use (PEP 562).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from algorithms.core.lazy import lazy_exports

if TYPE_CHECKING:
    from pymoo.core.problem import Problem

    from ._suite_problems import default_front_size

__all__ = [
    "HAS_FRONT",
    "MAX_N_OBJ",
    "MAX_N_VAR",
    "default_front_size",
    "suite_definitions",
    "suite_entries",
]

Factory = Callable[..., "Problem"]
Entry = tuple[str, Factory, str, dict[str, Any]]

#: Largest number of decision variables a factory accepts.
MAX_N_VAR = 10_000
#: Largest number of objectives a DTLZ factory accepts.
MAX_N_OBJ = 15

#: the entries of :func:`suite_entries` whose ``pareto_front()`` is a locally computed front;
#: the others' fronts are downloads in pymoo (or not theirs) and the report uses the runs' union
HAS_FRONT = frozenset(
    {f"zdt{i}" for i in (1, 2, 3, 4, 6)}
    | {f"dtlz{i}" for i in range(1, 8)}
    | {f"wfg{i}" for i in range(1, 10)}
    | {f"mw{i}" for i in (1, 2, 3, 4, 6, 8, 12)}
    | {"c1dtlz1", "c1dtlz3", "c2dtlz2", "c3dtlz4"}
)

#: names of :mod:`problems._suite_problems` reachable from here, loaded on first use
_LAZY = frozenset(
    {"MAX_FRONT_POINTS", "default_front_size"}
    | {f"ZDT{i}" for i in (1, 2, 3, 4, 6)}
    | {f"DTLZ{i}" for i in range(1, 8)}
)
__getattr__, __dir__ = lazy_exports(__name__, dict.fromkeys(_LAZY, "._suite_problems"))


# --------------------------------------------------------------------------------------------
# factories


def _named(factory: Factory, name: str, doc: str) -> Factory:
    factory.__name__ = f"make_{name}"
    factory.__qualname__ = factory.__name__
    factory.__doc__ = doc
    return factory


def _zdt_factory(name: str, default_n_var: int) -> Factory:
    def factory(*, n_var: int = default_n_var) -> Problem:
        from . import _suite_problems as impl

        cls = getattr(impl, name.upper())
        return cls(n_var=impl.check_int("n_var", n_var, 2, MAX_N_VAR))

    return _named(
        factory,
        name,
        f"{name.upper()} with ``n_var`` decision variables (integer in [2, {MAX_N_VAR}], "
        f"default {default_n_var}); 2 minimised objectives.",
    )


def _dtlz_factory(name: str, k: int, module: str = "_suite_problems") -> Factory:
    """A DTLZ-like factory: ``n_obj`` in [2, MAX_N_OBJ] (default 3), ``n_var`` in
    [n_obj, MAX_N_VAR] (default ``n_obj + k - 1``)."""

    def factory(*, n_var: int | None = None, n_obj: int = 3) -> Problem:
        from ._suite_problems import check_int

        m = check_int("n_obj", n_obj, 2, MAX_N_OBJ)
        if n_var is None:
            nv = m + k - 1
        else:
            why = f" (n_var >= n_obj = {m}, i.e. at least one distance variable)"
            nv = check_int("n_var", n_var, m, MAX_N_VAR, why)
        cls = getattr(importlib.import_module(f".{module}", __package__), name.upper())
        return cls(n_var=nv, n_obj=m)

    return _named(
        factory,
        name,
        f"{name.upper()} with ``n_obj`` minimised objectives (integer in [2, {MAX_N_OBJ}], "
        f"default 3) and ``n_var`` decision variables (integer in [n_obj, {MAX_N_VAR}]; "
        f"default n_obj + {k - 1}, i.e. k = {k} distance variables).",
    )


#: distance variables of a WFG problem when ``n_var`` is omitted (Huband et al. 2006: l = 20)
WFG_DISTANCE = 20


def _wfg_factory(name: str) -> Factory:
    even = name in ("wfg2", "wfg3")  # their non-separable reduction pairs the distance variables

    def factory(*, n_var: int | None = None, n_obj: int = 3, k: int | None = None) -> Problem:
        from . import _pymoo_problems as impl
        from ._suite_problems import check_int

        m = check_int("n_obj", n_obj, 2, MAX_N_OBJ)
        step = m - 1
        low = -(-4 // step) * step  # pymoo: k >= 4 and a multiple of n_obj - 1
        if k is None:
            kk = 4 if m == 2 else 2 * step
        else:
            kk = check_int("k", k, low, MAX_N_VAR - 1, f" (a multiple of n_obj - 1 = {step})")
            if kk % step:
                raise ValueError(
                    f"option 'k' must be a multiple of n_obj - 1 = {step} (pymoo's WFG), got {k!r}"
                )
        if n_var is None:
            nv = kk + WFG_DISTANCE
        else:
            why = f" (n_var > k = {kk}: at least one distance variable)"
            nv = check_int("n_var", n_var, kk + 1, MAX_N_VAR, why)
        if even and (nv - kk) % 2:
            raise ValueError(
                f"option 'n_var' must leave an even number of distance variables for "
                f"{name.upper()} (n_var - k = {nv} - {kk} is odd); use n_var = {nv + 1}"
            )
        return getattr(impl, name.upper())(n_var=nv, n_obj=m, k=kk)

    return _named(
        factory,
        name,
        f"{name.upper()} with ``n_obj`` minimised objectives (integer in [2, {MAX_N_OBJ}], "
        "default 3), ``k`` position variables (a multiple of n_obj - 1, >= 4; default 4 for "
        f"2 objectives, else 2 (n_obj - 1)) and ``n_var`` decision variables (default k + "
        f"{WFG_DISTANCE}).",
    )


def _mw_factory(name: str, scalable: bool) -> Factory:
    def check_n_var(n_var: Any, m: int) -> int:
        from ._suite_problems import check_int

        why = f" (n_var > n_obj = {m}: at least one distance variable)"
        return check_int("n_var", n_var, m + 1, MAX_N_VAR, why)

    def cls() -> Any:
        from . import _pymoo_problems as impl

        return getattr(impl, name.upper())

    if scalable:

        def factory(*, n_var: int | None = None, n_obj: int = 3) -> Problem:
            from ._suite_problems import check_int

            m = check_int("n_obj", n_obj, 2, MAX_N_OBJ)
            nv = m + 12 if n_var is None else check_n_var(n_var, m)
            return cls()(n_var=nv, n_obj=m)

        doc = (
            f"{name.upper()} (constrained) with ``n_obj`` minimised objectives (integer in "
            f"[2, {MAX_N_OBJ}], default 3) and ``n_var`` decision variables (integer in "
            f"[n_obj + 1, {MAX_N_VAR}], default n_obj + 12)."
        )
        return _named(factory, name, doc)

    def factory2(*, n_var: int = 15) -> Problem:
        return cls()(n_var=check_n_var(n_var, 2))

    doc = (
        f"{name.upper()} (constrained) with ``n_var`` decision variables (integer in "
        f"[3, {MAX_N_VAR}], default 15); 2 minimised objectives."
    )
    return _named(factory2, name, doc)


#: DAS-CMOP's default difficulty triple (eta, zeta, gamma): pymoo's difficulty 8
DASCMOP_DIFFICULTY = (0.5, 0.5, 0.5)


def _dascmop_factory(name: str) -> Factory:
    def factory(*, difficulty: Any = DASCMOP_DIFFICULTY) -> Problem:
        from . import _pymoo_problems as impl

        triple = _difficulty(difficulty)
        return getattr(impl, name.upper())(triple)

    return _named(
        factory,
        name,
        f"{name.upper()} (30 variables, constrained) with ``difficulty`` = [eta, zeta, gamma] "
        f"(the feasibility, convergence and diversity hardness, each in [0, 1]; default "
        f"{list(DASCMOP_DIFFICULTY)}).",
    )


def _difficulty(value: Any) -> tuple[float, float, float]:
    import math
    import numbers

    def number(v: Any) -> bool:
        return isinstance(v, numbers.Real) and not isinstance(v, bool)

    ok = isinstance(value, list | tuple) and len(value) == 3 and all(map(number, value))
    if not ok or not all(math.isfinite(float(v)) and 0.0 <= float(v) <= 1.0 for v in value):
        raise ValueError(
            "option 'difficulty' must be three numbers [eta, zeta, gamma] each in [0, 1], "
            f"e.g. [0.5, 0.5, 0.5]; got {value!r}"
        )
    return (float(value[0]), float(value[1]), float(value[2]))


def suite_entries() -> list[Entry]:
    """pymoo's test problems as ``(name, factory, description, options)`` tuples.

    Names are ``zdt1, zdt2, zdt3, zdt4, zdt6, dtlz1, ..., dtlz7``, ``wfg1, ..., wfg9``,
    ``mw1, ..., mw14``, ``dascmop1, ..., dascmop9``, ``c1dtlz1, c1dtlz3, c2dtlz2, c3dtlz1,
    c3dtlz4`` and ``dc1dtlz1, dc1dtlz3, dc2dtlz1, dc2dtlz3, dc3dtlz1, dc3dtlz3``.
    ``factory(**options)`` takes keyword options only and returns a fresh pymoo ``Problem``
    whose ``evaluate`` maps ``(n, n_var)`` decision vectors to ``(n, n_obj)`` minimised
    objectives (and ``(n, n_ieq_constr)`` constraints ``G <= 0`` for MW, DAS-CMOP, (D)C-DTLZ)
    and whose ``pareto_front()`` is computed locally for the names in :data:`HAS_FRONT` and is
    ``None`` for the others. ``options`` maps every option name to its default: ``n_var`` for
    ZDT (pymoo's default: 30, or 10 for ZDT4 and ZDT6); ``n_var`` and ``n_obj`` for DTLZ, where
    the listed ``n_var`` is the one for 3 objectives and an omitted ``n_var`` means
    ``n_obj + k - 1`` (k = 5 for DTLZ1, 10 for DTLZ2-6, 20 for DTLZ7; 10 for the (D)C-DTLZ
    problems but C3-DTLZ4's 5, pymoo's defaults); ``n_var``, ``n_obj`` and ``k`` for WFG;
    ``n_var`` (and ``n_obj`` for MW4, MW8, MW14) for MW; ``difficulty`` for DAS-CMOP.
    Out-of-range values raise ``ValueError`` naming the option, the value and the allowed
    range.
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
    wfg = [
        "convex and mixed front, flat and polynomial bias",
        "convex disconnected front, non-separable",
        "linear degenerate front, non-separable",
        "concave front, multimodal",
        "concave front, deceptive",
        "concave front, non-separable",
        "concave front, parameter-dependent bias",
        "concave front, parameter-dependent, non-separable",
        "concave front, deceptive, multimodal, non-separable",
    ]
    cdtlz: list[tuple[str, int, str]] = [
        ("c1dtlz1", 10, "DTLZ1 with a linear constraint far from the front"),
        ("c1dtlz3", 10, "DTLZ3 with a spherical band that blocks convergence"),
        ("c2dtlz2", 10, "DTLZ2 with only parts of the front feasible"),
        ("c3dtlz1", 10, "DTLZ1 with n_obj linear constraints: front on their boundary"),
        ("c3dtlz4", 5, "DTLZ4 with n_obj quadratic constraints: front on their boundary"),
        ("dc1dtlz1", 10, "DTLZ1 with a constraint on x1: a disconnected front"),
        ("dc1dtlz3", 10, "DTLZ3 with a constraint on x1: a disconnected front"),
        ("dc2dtlz1", 10, "DTLZ1 with constraints on g: narrow feasible bands"),
        ("dc2dtlz3", 10, "DTLZ3 with constraints on g: narrow feasible bands"),
        ("dc3dtlz1", 10, "DTLZ1 with n_obj constraints on x and g"),
        ("dc3dtlz3", 10, "DTLZ3 with n_obj constraints on x and g"),
    ]
    entries: list[Entry] = []
    options: dict[str, Any]
    for name, n_var, text in zdt:
        description = f"{name.upper()}: 2 objectives, {text}"
        entries.append((name, _zdt_factory(name, n_var), description, {"n_var": n_var}))
    for name, k, text in dtlz:
        description = f"{name.upper()}: scalable (n_obj, n_var = n_obj + {k - 1}), {text}"
        options = {"n_var": 3 + k - 1, "n_obj": 3}
        entries.append((name, _dtlz_factory(name, k), description, options))
    for i, text in enumerate(wfg, start=1):
        name = f"wfg{i}"
        description = f"WFG{i}: scalable (n_obj, k, n_var = k + {WFG_DISTANCE}), {text}"
        options = {"n_var": 4 + WFG_DISTANCE, "n_obj": 3, "k": 4}
        entries.append((name, _wfg_factory(name), description, options))
    for i in range(1, 15):
        name = f"mw{i}"
        scalable = i in (4, 8, 14)
        shape = "scalable (n_obj, n_var = n_obj + 12)" if scalable else "2 objectives, n_var"
        description = f"MW{i}: constrained, {shape}"
        options = {"n_var": 15, "n_obj": 3} if scalable else {"n_var": 15}
        entries.append((name, _mw_factory(name, scalable), description, options))
    for i in range(1, 10):
        name = f"dascmop{i}"
        m = 2 if i <= 6 else 3
        description = f"DAS-CMOP{i}: {m} objectives, 30 variables, difficulty [eta, zeta, gamma]"
        options = {"difficulty": list(DASCMOP_DIFFICULTY)}
        entries.append((name, _dascmop_factory(name), description, options))
    for name, k, text in cdtlz:
        description = f"{name.upper()}: constrained, scalable (n_var = n_obj + {k - 1}), {text}"
        options = {"n_var": 3 + k - 1, "n_obj": 3}
        entries.append((name, _dtlz_factory(name, k, "_pymoo_problems"), description, options))
    return entries


def suite_definitions() -> list[tuple[str, str, list[str]]]:
    """The suites of pymoo's test problems as ``(name, description, problem names)``: every
    member with its default options. ``cdtlz`` holds the C-DTLZ and the DC-DTLZ problems."""
    names = [entry[0] for entry in suite_entries()]

    def of(prefix: str) -> list[str]:
        return [n for n in names if n.rstrip("0123456789") == prefix]

    return [
        ("zdt", "ZDT1-4, ZDT6: 2 objectives, unconstrained", of("zdt")),
        ("dtlz", "DTLZ1-7 with 3 objectives, unconstrained", of("dtlz")),
        ("wfg", "WFG1-9 with 3 objectives, unconstrained", of("wfg")),
        ("mw", "MW1-14: constrained, 2 or 3 objectives", of("mw")),
        ("dascmop", "DAS-CMOP1-9: constrained, difficulty [0.5, 0.5, 0.5]", of("dascmop")),
        (
            "cdtlz",
            "C1/C2/C3-DTLZ and DC1/DC2/DC3-DTLZ: constrained, 3 objectives",
            [n for n in names if n.startswith(("c1", "c2", "c3", "dc"))],
        ),
    ]
