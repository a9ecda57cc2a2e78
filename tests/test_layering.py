"""The architecture as the imports show it: no import cycle among the project's modules, and
the layers hold (``algorithms/`` imports neither ``problems/`` nor ``benchmark/``;
``problems/`` may build on ``algorithms.core`` only, never on ``benchmark/``).

Imports are read from the source (``ast``), every ``import`` statement at any depth, those
under ``if TYPE_CHECKING:`` included: an annotation-only import never runs, but it is a
dependency of the design all the same, and counting it keeps a cycle from hiding there. A
function-level import counts too: a deferred import hides a cycle from the interpreter, not
from the reader. Our studies (``studies/``) may use the product; the product (the installed
packages) imports neither the studies nor the tests.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("algorithms", "problems", "benchmark", "studies", "tests")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _imports(name: str, path: Path, modules: dict[str, Path]) -> tuple[set[str], set[str]]:
    """(modules imported at module level, modules imported anywhere) by module ``name``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    top: set[str] = set()
    anywhere: set[str] = set()

    def resolve(base: str, names: list[str]) -> set[str]:
        found = {base} if base in modules else set()
        for n in names:  # `from pkg import mod` imports a module too
            if f"{base}.{n}" in modules:
                found.add(f"{base}.{n}")
        while base and base not in modules and not found:
            base = base.rpartition(".")[0]
            if base in modules:
                found.add(base)
        return found

    def visit(node: ast.AST, module_level: bool) -> None:
        for child in ast.iter_child_nodes(node):
            level = module_level and not isinstance(
                child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda
            )
            found: set[str] = set()
            if isinstance(child, ast.Import):
                for alias in child.names:
                    found |= resolve(alias.name, [])
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                found |= resolve(target, [a.name for a in child.names])
            found.discard(name)
            anywhere.update(found)
            if level:
                top.update(found)
            visit(child, level)

    visit(tree, True)
    return top, anywhere


@pytest.fixture(scope="module")
def graph() -> dict[str, tuple[set[str], set[str]]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_no_import_cycle(graph: dict[str, tuple[set[str], set[str]]]) -> None:
    # a package's __init__ importing its own submodules is how packages work, not a cycle:
    # only edges between modules that are not each other's package count
    def edges(name: str) -> set[str]:
        return {m for m in graph[name][1] if not name.startswith(m + ".") and m in graph}

    cycles: list[list[str]] = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def walk(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges(node)):
            if state.get(nxt) == 1:
                cycles.append([*stack[stack.index(nxt) :], nxt])
            elif nxt not in state:
                walk(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            walk(node)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


@pytest.mark.parametrize(
    ("layer", "forbidden"),
    [
        ("algorithms", ("problems", "benchmark", "studies", "tests")),
        ("problems", ("benchmark", "studies", "tests")),
        ("benchmark", ("studies", "tests")),
    ],
)
def test_layers_hold(
    graph: dict[str, tuple[set[str], set[str]]], layer: str, forbidden: tuple[str, ...]
) -> None:
    bad = sorted(
        f"{name} imports {m}"
        for name, (_, anywhere) in graph.items()
        if name.split(".")[0] == layer
        for m in anywhere
        if m.split(".")[0] in forbidden
    )
    assert not bad, "\n".join(bad)


def test_problems_use_only_the_core_of_algorithms(
    graph: dict[str, tuple[set[str], set[str]]],
) -> None:
    bad = sorted(
        f"{name} imports {m}"
        for name, (_, anywhere) in graph.items()
        if name.split(".")[0] == "problems"
        for m in anywhere
        if m.split(".")[0] == "algorithms"
        and not (m == "algorithms" or m.startswith("algorithms.core"))
    )
    assert not bad, "\n".join(bad)


def test_the_graph_sees_real_imports(graph: dict[str, tuple[set[str], set[str]]]) -> None:
    # the reader must find imports it is meant to police, or every check above passes vacuously
    assert "benchmark.store" in graph["benchmark.experiments.component"][0]
    assert "problems" in graph["benchmark.experiments.config"][0]
    assert any(m.startswith("problems.planning") for m in graph["problems._builtins"][0])


def test_the_toolchain_is_below_both_evaluator_paths(
    graph: dict[str, tuple[set[str], set[str]]],
) -> None:
    # compiler, code generation and cache are used by the scalar and SIMD paths and use
    # neither (their old mutual import was a cycle)
    toolchain = "problems.planning.toolchain"
    assert toolchain in graph["problems.planning.simd"][0]
    assert toolchain in graph["problems.planning.compiled"][1]
    assert {m for m in graph[toolchain][1] if m.startswith("problems")} <= {"problems.cache"}
    assert not {m for m in graph["problems.cache"][1] if m.startswith("problems")}
