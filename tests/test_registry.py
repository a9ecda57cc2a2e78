"""The one registry type (``algorithms.core.registry.Registry``), checked on its own and
through each kind's public functions: problems, optimisers and indicators name, order, refuse
and look up their entries the same way."""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Iterator
from types import ModuleType
from typing import Any

import catalogue
import pytest

import algorithms
import problems
from algorithms import _registry as algorithm_registry
from algorithms.core.registry import BUILTIN, Registry
from benchmark import indicators
from problems import _registry as problem_registry


@pytest.fixture(autouse=True)
def isolated(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Entries registered by a test vanish after it: catalogue keeps every registry's entries
    in its module-level ``REGISTRY``, read at each call, so a copy stands in for it."""
    monkeypatch.setattr(catalogue, "REGISTRY", dict(catalogue.REGISTRY))
    yield


@dataclasses.dataclass(frozen=True)
class Kind:
    """One registry kind: its store, its public module and how to register a valid entry."""

    registry: Registry[Any]
    module: ModuleType
    add: Callable[..., Any]
    #: a misspelt built-in name and the built-in it is closest to
    typo: tuple[str, str]


KINDS = {
    "algorithm": Kind(
        algorithm_registry.REGISTRY,
        algorithms,
        lambda name, **kw: algorithms.register(name, lambda pop_size=10: None, **kw),
        ("nsga22", "nsga2"),
    ),
    "problem": Kind(
        problem_registry.REGISTRY,
        problems,
        lambda name, **kw: problems.register(name, lambda n_var=2: None, **kw),
        ("zdt7", "zdt6"),
    ),
    "indicator": Kind(
        indicators.REGISTRY,
        indicators,
        lambda name, **kw: indicators.register(
            name, lambda f, r: 0.0, higher_is_better=False, pareto_compliant=True, **kw
        ),
        ("igd_pluss", "igd_plus"),
    ),
}


@pytest.fixture(params=list(KINDS))
def kind(request: pytest.FixtureRequest) -> Kind:
    return KINDS[request.param]


def test_the_three_kinds_are_one_type_over_their_own_entry_records() -> None:
    expected = {
        "algorithm": ("algorithms", algorithms.AlgorithmEntry),
        "problem": ("problems", problems.ProblemEntry),
        "indicator": ("indicators", indicators.IndicatorEntry),
    }
    for name, k in KINDS.items():
        assert isinstance(k.registry, Registry)
        assert (k.registry.kind, k.registry.plural, k.registry.entry_type) == (
            name,
            *expected[name],
        )
        assert k.module.names() == k.registry.names()
        assert all(k.module.describe(n) is k.registry.describe(n) for n in k.registry.names())


def test_builtins_keep_the_projects_order() -> None:
    """What the report's columns and `bench list` show first."""
    assert indicators.names() == ["hv", "rel_hv", "gspread", "igd_plus"]
    assert problems.names()[:2] == ["paper", "paper-tight"]
    assert algorithms.names()[0] == "mopso"


def test_names_are_builtins_in_registration_order_then_the_rest_sorted(kind: Kind) -> None:
    reg = kind.registry
    # earlier tests of the session may have loaded plug-ins: split what is there by the rule
    builtins = [n for n in reg.names() if reg.describe(n).origin == BUILTIN]
    others = [n for n in reg.names() if reg.describe(n).origin != BUILTIN]
    assert others == sorted(others)
    kind.add("zz-plugin", origin="test plug-in")
    kind.add("t-late")  # no origin: built-in, so after the others registered so far
    kind.add("aa-plugin", origin="another plug-in")
    rest = sorted([*others, "aa-plugin", "zz-plugin"])
    assert kind.module.names() == [*builtins, "t-late", *rest]
    assert list(reg.entries()) == kind.module.names()
    kind.add("t-late", origin="test plug-in", replace=True)  # no longer built-in: sorted
    assert kind.module.names() == [*builtins, *sorted([*rest, "t-late"])]


def test_a_taken_name_is_refused_unless_replaced(kind: Kind) -> None:
    builtin = kind.registry.names()[0]
    with pytest.raises(
        ValueError,
        match=rf"{kind.registry.kind} '{builtin}' is already registered \(built-in\); pass "
        "replace=True to replace it or choose another name",
    ):
        kind.add(builtin)
    first = kind.add("t-dup", origin="test plug-in")
    with pytest.raises(ValueError, match=r"'t-dup' is already registered \(test plug-in\)"):
        kind.add("t-dup")
    assert kind.module.describe("t-dup") is first
    second = kind.add("t-dup", origin="test plug-in", description="again", replace=True)
    assert kind.module.describe("t-dup") is second and second.description == "again"
    assert kind.module.names().count("t-dup") == 1


@pytest.mark.parametrize("bad", ["", " padded", "padded ", None, 3])
def test_malformed_names_are_refused(kind: Kind, bad: Any) -> None:
    rule = f"{kind.registry.kind} name {bad!r} must be a non-empty string without outer spaces"
    with pytest.raises(ValueError, match=re.escape(rule)):
        kind.add(bad)


def test_an_unknown_name_names_the_closest_and_every_valid_one(kind: Kind) -> None:
    typo, meant = kind.typo
    reg = kind.registry
    with pytest.raises(ValueError) as err:
        kind.module.describe(typo)
    message = str(err.value)
    assert message.startswith(f"unknown {reg.kind} {typo!r}. Did you mean {meant!r}")
    assert message.endswith(f" Valid {reg.plural}: {', '.join(reg.names())}")
    with pytest.raises(ValueError) as far:
        kind.module.describe("qqqqqqqqqq")
    assert "Did you mean" not in str(far.value)


def test_membership_never_raises(kind: Kind) -> None:
    assert kind.registry.names()[0] in kind.registry
    for absent in ("no-such-entry", None, 3, ["a", "list"]):
        assert absent not in kind.registry


def test_a_non_callable_is_refused(kind: Kind) -> None:
    register = kind.module.register
    extra = (
        {"higher_is_better": True, "pareto_compliant": True} if kind.module is indicators else {}
    )
    with pytest.raises(TypeError, match=r"'t-bad': (factory|function) 42 is not callable"):
        register("t-bad", 42, **extra)
    assert "t-bad" not in kind.registry


@dataclasses.dataclass(frozen=True)
class Widget:
    name: str
    origin: str = BUILTIN


def test_the_type_on_its_own() -> None:
    reg = Registry("widget", Widget, namespace="trajbench-test")
    assert (reg.plural, len(reg), reg.names()) == ("widgets", 0, [])
    for name, origin in [("b", BUILTIN), ("z", "x"), ("a", BUILTIN), ("m", "y")]:
        reg.add(Widget(name, origin))
    assert reg.names() == ["b", "a", "m", "z"] and len(reg) == 4
    with pytest.raises(TypeError, match="widget registry holds Widget entries, not str"):
        reg.add("c")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"unknown widget 'c'\. Valid widgets: b, a, m, z$"):
        reg.describe("c")
    with pytest.raises(TypeError, match="is not a dataclass"):
        Registry("thing", str, namespace="trajbench-test")
    assert Registry("gadget", Widget, plural="gadgetry", namespace="trajbench-test").plural == (
        "gadgetry"
    )


def test_signature_options_read_keyword_parameters_and_refuse_the_rest() -> None:
    reg = Registry("widget", Widget, namespace="trajbench-test")

    def full(*args: Any, pop_size: int = 10, eta: float = 20.0, **more: Any) -> None: ...

    assert reg.signature_options("w", full) == ({"pop_size": 10, "eta": 20.0}, True)
    assert reg.signature_options("w", lambda a=1, b=2: None) == ({"a": 1, "b": 2}, False)
    with pytest.raises(TypeError, match=r"widget 'w': factory .* parameter 'a' must be usable"):
        reg.signature_options("w", lambda a, b=2: None)
    with pytest.raises(TypeError, match="parameter 'a' must be usable as a keyword"):
        reg.signature_options("w", lambda a=1, /, b=2: None)
    with pytest.raises(TypeError, match="has no inspectable signature"):
        reg.signature_options("w", max)  # no signature in its C code


@pytest.mark.parametrize(
    ("entry", "config"),
    [
        ("mopso", "algorithms.mopso.config:MOPSOConfig"),
        ("smpso", "algorithms.smpso.config:SMPSOConfig"),
    ],
)
def test_a_factory_signature_states_its_config_dataclass_defaults(entry: str, config: str) -> None:
    """The swarms' options are declared once, on their configuration dataclass; the factory's
    keyword defaults (what ``bench list`` and the run keys read) must say the same, option
    for option (``archive_size=None`` on the MOPSO means "the swarm's size", its config's
    resolved default)."""
    import dataclasses
    import importlib

    import algorithms

    module, name = config.split(":")
    fields = {
        f.name: f.default
        for f in dataclasses.fields(getattr(importlib.import_module(module), name))
    }
    options = dict(algorithms.describe(entry).options)
    assert set(options) <= set(fields), set(options) - set(fields)
    differ = {k: (v, fields[k]) for k, v in options.items() if v != fields[k] and v is not None}
    assert not differ, differ


def test_an_entry_registered_for_a_while_is_taken_out_again() -> None:
    import algorithms
    import problems
    from benchmark import indicators

    facts = {indicators: {"higher_is_better": True, "pareto_compliant": False}}
    for module, factory in (
        (algorithms, lambda pop_size=10: None),
        (problems, lambda: None),
        (indicators, lambda front, reference: 0.0),
    ):
        module.register("test-for-a-while", factory, **facts.get(module, {}))
        assert "test-for-a-while" in module.names()
        entry = module.unregister("test-for-a-while")
        assert entry.name == "test-for-a-while" and "test-for-a-while" not in module.names()
        with pytest.raises(ValueError, match=r"unknown \w+ 'test-for-a-while'"):
            module.unregister("test-for-a-while")


def test_importing_the_core_registers_nothing() -> None:
    """The built-in optimisers, problems and suites are registered when a registry is first
    read, not when a package is imported (problems/ imports algorithms.core; that has no side
    effect), and reading the suites registers the problems they name."""
    import subprocess
    import sys

    code = (
        "import algorithms.core.options, algorithms, problems\n"
        "from algorithms import _registry\n"
        "from problems import _registry as p, _suite_registry as s\n"
        "before = [r._builtins is not None for r in (_registry.REGISTRY, p.REGISTRY, s.REGISTRY)]\n"
        "n = len(algorithms.names()), len(problems.suite_names())\n"
        "after = [r._builtins is None for r in (_registry.REGISTRY, p.REGISTRY, s.REGISTRY)]\n"
        "print(*before, n[0] > 10, n[1] > 5, *after)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True"] * 8
