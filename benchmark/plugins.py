"""Plug-ins: optimisers, problems, indicators and suites from outside the project.

Two ways in, both registered into the same registries as the built-ins:

* **Entry points** of an installed distribution, in the groups ``trajbench.algorithms``,
  ``trajbench.problems``, ``trajbench.indicators`` and ``trajbench.suites``; the entry's name
  is the registry name, its object the factory (for indicators: the function; for suites: the
  members, a sequence of ``problems.SuiteMember`` or a zero-argument callable returning one).
  They are loaded once per process on first use, in the main process and in every worker;
  suites last, so that their members may be plug-in problems.
* **Import paths** ``module:callable`` given where a name is expected (``--algo``,
  ``--problem``, TOML, the Python API), with the current folder on ``sys.path``; the
  registry name is the import path itself.

Either way, optional registration facts are read from a mapping attribute ``trajbench_info``
on the object and passed on to the kind's ``register``: its keys are that function's
keyword-only parameters except ``origin`` and ``replace``, which the loader sets
(:func:`facts`; e.g. ``description``, ``constraints``, ``tags`` for an optimiser). The list is
read from the signature, so a fact added to a ``register`` is accepted here with no other
change. An unknown key makes the plug-in unusable with a message naming the valid keys: an
entry point is reported broken, a ``module:callable`` path raises :class:`PluginError`.

A plug-in that fails to import, or whose name clashes with a registered one, is kept out and
reported (:func:`broken`) in one line naming it and its distribution; everything else keeps
working, and asking for that name raises :class:`PluginError` (a ``ValueError``).

Every plug-in's provenance (:func:`provenance`: the import path, the distribution and its
version when there is one, the SHA-256 of the source file) is stored in its runs' records;
version and source hash are part of the run key, so edited plug-in code never reuses runs
made by its old code.
"""

from __future__ import annotations

import difflib
import hashlib
import importlib
import inspect
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import algorithms
import problems
from algorithms import _registry as _algorithm_registry
from algorithms.core.registry import Registry
from problems import _registry as _problem_registry
from problems import _suite_registry

from . import indicators


class PluginError(ValueError):
    """A plug-in cannot be used (the message names it, its origin and what went wrong)."""


#: ``register`` keywords the loader sets itself, so a plug-in may not declare them
_SET_BY_LOADER = frozenset({"origin", "replace"})


@dataclass(frozen=True)
class _Kind:
    """One kind of plug-in: its registry and the function that registers an entry of it."""

    registry: Registry[Any]
    register: Callable[..., Any]

    @property
    def singular(self) -> str:
        return self.registry.kind

    @property
    def facts(self) -> tuple[str, ...]:
        """The registration facts a plug-in may declare in ``trajbench_info``: the keyword-only
        parameters of ``register`` (in its order) but the ones the loader sets."""
        params = inspect.signature(self.register).parameters.values()
        return tuple(
            p.name for p in params if p.kind is p.KEYWORD_ONLY and p.name not in _SET_BY_LOADER
        )


_KINDS: dict[str, _Kind] = {
    kind.registry.plural: kind
    for kind in (
        _Kind(_algorithm_registry.REGISTRY, algorithms.register),
        _Kind(_problem_registry.REGISTRY, problems.register),
        _Kind(indicators.REGISTRY, indicators.register),
        _Kind(_suite_registry.REGISTRY, problems.register_suite),
    )
}
KINDS = tuple(_KINDS)
GROUP = {kind: f"trajbench.{kind}" for kind in KINDS}

_loaded = False
_broken: dict[tuple[str, str], str] = {}
#: plug-ins left out because their name is taken: reported, but the name keeps working
_clashes: dict[tuple[str, str], str] = {}
_provenance: dict[tuple[str, str], dict[str, Any]] = {}
#: the source file of every loaded entry-point object, kept out of the provenance (which is
#: hashed into run keys) and read when checking for edits
_entry_point_sources: dict[tuple[str, str], str | None] = {}


def _dist_label(ep: metadata.EntryPoint) -> tuple[str | None, str | None]:
    dist = getattr(ep, "dist", None)
    if dist is None:
        return None, None
    return str(dist.metadata["Name"]), str(dist.version)


def load_entry_points(*, reload: bool = False) -> None:
    """Register every installed plug-in (once per process unless ``reload``)."""
    global _loaded
    if _loaded and not reload:
        return
    _loaded = True
    for kind in KINDS:
        for ep in metadata.entry_points(group=GROUP[kind]):
            _load_one(kind, ep)


def _load_one(kind: str, ep: metadata.EntryPoint) -> None:
    spec = _KINDS[kind]
    dist, version = _dist_label(ep)
    where = f"{dist} {version}" if dist else ep.value
    what = f"plug-in {spec.singular} {ep.name!r} ({ep.value}, from {where})"
    origin = f"{dist} {version}" if dist else f"entry point {ep.value}"
    if ep.name in spec.registry:
        held = spec.registry.describe(ep.name).origin
        if held != origin:
            _clashes[(kind, ep.name)] = (
                f"{what} is ignored: its name clashes with the {held} entry {ep.name!r}"
            )
        return
    try:
        obj = ep.load()
        spec.register(ep.name, obj, origin=origin, **declared_facts(kind, obj))
    except Exception as exc:  # a broken plug-in must never take the host down
        _broken[(kind, ep.name)] = f"{what} failed to load: {type(exc).__name__}: {exc}"
        return
    _provenance[(kind, ep.name)] = {
        "entry_point": f"{GROUP[kind]}:{ep.name} = {ep.value}",
        "import_path": ep.value,
        "distribution": dist,
        "version": version,
        "source_sha256": _source_hash(obj),
    }
    _entry_point_sources[(kind, ep.name)] = _source_file(obj)


def facts(kind: str) -> tuple[str, ...]:
    """The ``trajbench_info`` keys a plug-in of ``kind`` may declare, in ``register``'s order."""
    return _KINDS[kind].facts


def declared_facts(kind: str, obj: Any) -> dict[str, Any]:
    """The registration facts a plug-in object declares in its ``trajbench_info`` mapping
    (none without one), passed on to the ``register`` of ``kind`` as keywords.

    Raises ``TypeError`` when ``trajbench_info`` is not a mapping and ``ValueError`` for a key
    that is not a fact of that kind, naming the closest fact and every valid one.
    """
    info = getattr(obj, "trajbench_info", None)
    if info is None:
        return {}
    facts = _KINDS[kind].facts
    if not isinstance(info, Mapping):
        raise TypeError(
            f"trajbench_info must be a mapping of registration facts, not "
            f"{type(info).__name__}; valid keys: {', '.join(facts)}"
        )
    unknown = sorted(map(str, set(info) - set(facts)))
    if unknown:
        close = {c for key in unknown for c in difflib.get_close_matches(key, facts, n=1)}
        hint = f" (did you mean {', '.join(map(repr, sorted(close)))}?)" if close else ""
        raise ValueError(
            f"trajbench_info has unknown key(s) {', '.join(map(repr, unknown))}{hint}; valid "
            f"keys for {_KINDS[kind].singular} plug-ins: {', '.join(facts)}"
        )
    return dict(info)


def broken() -> list[str]:
    """One line per plug-in that could not be registered (after loading the entry points)."""
    load_entry_points()
    found = _broken | _clashes
    return [found[k] for k in sorted(found)]


def is_import_path(name: str) -> bool:
    """Whether ``name`` has the ``module:callable`` form."""
    module, sep, attr = name.partition(":")
    return bool(sep and module and attr) and " " not in name


def resolve(kind: str, name: str) -> Any:
    """The registry entry for ``name`` of ``kind`` (``algorithms``, ``problems``,
    ``indicators`` or ``suites``), loading entry points and importing a ``module:callable`` path first.

    Raises :class:`PluginError` for a broken plug-in or an import path that does not
    resolve, and the registry's ``ValueError`` for an unknown name.
    """
    load_entry_points()
    spec = _KINDS[kind]
    if (kind, name) in _broken:
        raise PluginError(_broken[(kind, name)])
    if is_import_path(name) and name not in spec.registry:
        _import_path(kind, name)
    elif kind == "problems" and _is_cell_file(name) and name not in spec.registry:
        _cell_file(name)
    elif kind in ("problems", "suites") and _is_suite_file(name) and name not in spec.registry:
        _suite_file(name)
    elif (kind, name) in _provenance:
        _refresh(kind, name)
    return spec.registry.describe(name)


def _is_cell_file(name: str) -> bool:
    from problems.cells import is_cell_file

    return is_cell_file(name)


def _cell_file(name: str, *, replace: bool = False) -> None:
    """Register the cell file ``name`` (a path, :mod:`problems.cells`) as a robot problem under
    that name; its canonical content and arm are its source hash (in its run keys)."""
    import problems
    from problems.cells import problem_entry, read_cell

    try:
        cell = read_cell(name)
        factory, facts = problem_entry(cell)
    except ValueError as exc:
        raise PluginError(str(exc)) from None
    problems.register(
        name, factory, origin=f"cell file {cell.path.resolve()}", replace=replace, **facts
    )
    _provenance[("problems", name)] = {
        "cell_file": name,
        "file": str(cell.path.resolve()),
        "version": None,
        "source_sha256": cell.sha256,
        "file_sha256": _file_hash(str(cell.path)),
    }


def _is_suite_file(name: str) -> bool:
    from problems.families.own import is_suite_file

    return is_suite_file(name)


def _suite_file(name: str, *, replace: bool = False) -> None:
    """Register the suite file ``name`` (a path, :mod:`problems.families.own`) as a problem
    (option ``instance``) and a suite of the same name; the suite's content hash is the
    problem's source hash."""
    import problems
    from problems.families.own import registry_entries

    try:
        suite, factory, facts, members = registry_entries(name)
    except ValueError as exc:
        raise PluginError(str(exc)) from None
    origin = f"suite file {suite.path.resolve()}"
    problems.register(name, factory, origin=origin, replace=replace, **facts)
    problems.register_suite(
        name, members, description=facts["description"], origin=origin, replace=replace
    )
    record = {
        "suite_file": name,
        "file": str(suite.path.resolve()),
        "version": None,
        "source_sha256": suite.content_sha256,
        "file_sha256": _file_hash(str(suite.path)),
    }
    _provenance[("problems", name)] = record
    _provenance[("suites", name)] = record


def _refresh(kind: str, name: str) -> None:
    """A plug-in whose source file changed since it was imported in this process (edited in
    a notebook session): a ``module:callable`` is re-imported so that the new code runs under
    its new key; an installed one cannot be, and is refused."""
    prov = _provenance[(kind, name)]
    if "cell_file" in prov:  # an edited cell file is read again, under its new key
        if _file_hash(prov["file"]) != prov["file_sha256"]:
            del _provenance[(kind, name)]
            _cell_file(name, replace=True)
        return
    if "suite_file" in prov:  # an edited suite file is read again (and refused if damaged)
        if _file_hash(prov["file"]) != prov["file_sha256"]:
            del _provenance[("problems", name)], _provenance[("suites", name)]
            _suite_file(name, replace=True)
        return
    source = prov.get("file") or _entry_point_sources.get((kind, name))
    if source is None or _file_hash(source) == prov.get("source_sha256"):
        return
    if "entry_point" in prov or not is_import_path(name):
        raise PluginError(
            f"plug-in {_KINDS[kind].singular} {name!r}: its source {source} changed since it was "
            "loaded in this process; restart Python so that runs and keys follow the new code"
        )
    module = importlib.import_module(name.partition(":")[0])
    importlib.reload(module)
    del _provenance[(kind, name)]
    _import_path(kind, name, replace=True)


def _import_path(kind: str, name: str, *, replace: bool = False) -> None:
    module_name, _, attr = name.partition(":")
    cwd = os.getcwd()
    if cwd not in sys.path:
        sys.path.insert(0, cwd)  # the documented rule: modules in the current folder are found
    what = f"{_KINDS[kind].singular} {name!r}"
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        raise PluginError(
            f"{what}: cannot import module {module_name!r} ({type(exc).__name__}: {exc}); "
            "check the path (module:callable, the module in the current folder or installed)"
        ) from None
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise PluginError(f"{what}: module {module_name!r} has no attribute {attr!r}")
        obj = getattr(obj, part)
    source = _source_file(obj)
    dist, version = _distribution_of(module_name)
    try:
        _KINDS[kind].register(
            name,
            obj,
            origin=f"module {source or module_name}",
            replace=replace,
            **declared_facts(kind, obj),
        )
    except (TypeError, ValueError) as exc:
        raise PluginError(f"{what}: {exc}") from None
    _provenance[(kind, name)] = {
        "import_path": name,
        "file": source,
        "distribution": dist,
        "version": version,
        "source_sha256": _source_hash(obj),
    }


def provenance(kind: str, name: str) -> dict[str, Any] | None:
    """Where a plug-in's code came from (``None`` for built-ins)."""
    return _provenance.get((kind, name))


def module_file(kind: str, name: str) -> Path | None:
    """The single source file of a ``module:callable`` plug-in that belongs to no
    distribution (what a Dask cluster must receive), else ``None``."""
    prov = _provenance.get((kind, name))
    if not prov or prov.get("distribution") or not prov.get("file") or "entry_point" in prov:
        return None
    if "cell_file" in prov or "suite_file" in prov:  # data: workers read it from its path
        return None
    return Path(prov["file"])


def _source_file(obj: Any) -> str | None:
    target = getattr(obj, "func", obj)  # functools.partial
    try:
        path = inspect.getsourcefile(target)
    except TypeError:
        return None
    return str(Path(path).resolve()) if path else None


def _source_hash(obj: Any) -> str | None:
    path = _source_file(obj)
    return None if path is None else _file_hash(path)


def _file_hash(path: str) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def _distribution_of(module_name: str) -> tuple[str | None, str | None]:
    top = module_name.split(".")[0]
    dists = metadata.packages_distributions().get(top, [])
    if not dists:
        return None, None
    try:
        return dists[0], metadata.version(dists[0])
    except metadata.PackageNotFoundError:
        return dists[0], None


def entries(kind: str) -> Mapping[str, Any]:
    """Every registered entry of ``kind`` (built-ins and loaded plug-ins) by name, in the
    registries' one order: built-ins as registered, then plug-ins sorted by name."""
    load_entry_points()
    return _KINDS[kind].registry.entries()
