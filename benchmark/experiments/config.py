"""An experiment as validated data: problems × algorithms × seeds at one budget.

Built from a TOML file (``bench run --config``) and/or command-line flags (flags win); every
value is checked once here, with an error that names the value and what is allowed.

TOML layout::

    name = "demo"            # experiment folder under ``out``
    out = "results"          # relative paths are taken from the current directory
    budget = 20000           # evaluations per run (the same for every algorithm)
    pop = 100                # pop_size of every algorithm (omit: each algorithm's default)
    seeds = 10               # seed indices 0..9, or: seed_list = [0, 3, 7]
    master_seed = 0
    checkpoints = 20         # archive snapshots per run, for anytime curves
    suites = ["zdt"]         # or suite = "zdt": every member is run as a problem

    [[problems]]
    name = "paper"
    options = { n_steps = 400 }

    [[algorithms]]
    name = "mopso"
    options = { archive_size = 200 }
"""

from __future__ import annotations

import dataclasses
import functools
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import algorithms
import problems
from algorithms.core.options import check_value
from algorithms.gradient.entries import NEEDS_GRAPH
from algorithms.population import check_pop_size

from .. import plugins
from ..paths import results_dir
from .component import Component
from .options import (
    DEFAULT_BUDGET,
    DEFAULT_SEEDS,
    PRESET_NAMES,
    TOML_KEYS,
    UNCAPPED_BUDGET,
    ConfigError,
    ExperimentOptions,
)

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")

_DECLARED = {f.name: f for f in dataclasses.fields(ExperimentOptions)}


def preset_values(name: str | None) -> dict[str, Any]:
    """What preset ``name`` sets (``None``: nothing): for ``"paper"``, the population and the
    repository of the ``mopso-paper`` entry, for every MOPSO with a repository, and a budget
    of that swarm for :data:`~algorithms.mopso.config.PAPER_FLIGHTS` flights after the first."""
    if name is None:
        return {}
    if name not in PRESET_NAMES:  # _checked refused it already; kept for direct callers
        raise ConfigError(f"preset={name!r} is not allowed; use one of {', '.join(PRESET_NAMES)}")
    from algorithms.mopso.config import PAPER_FLIGHTS

    scale = algorithms.describe("mopso-paper").options
    pop, archive = int(scale["pop_size"]), int(scale["archive_size"])
    return {
        "pop": pop,
        "budget": pop * (1 + PAPER_FLIGHTS),
        "algorithm_options": {
            name: {"archive_size": archive} for name in ("mopso", "mopso-hv", "mopso-cd")
        },
    }


@dataclass(frozen=True)
class Experiment(ExperimentOptions):
    """Everything that defines a campaign, as validated values (building the components is
    :meth:`validate`'s job).

    The fields are declared once in :class:`~.options.ExperimentOptions` (type, rule, default,
    help): they are the experiment file's keys and the flags of ``bench run``. A problem or an
    algorithm is a registry name, a ``(name, {options})`` pair, a ``{"name": ..., "options":
    ...}`` table or a ``module:callable`` import path. ``seeds`` is a count (indices
    0..seeds−1 of the master seed sequence) or ``seed_list`` gives the indices; ``budget``
    and ``pop`` default to the preset's (else 20,000 and each algorithm's own). After
    construction every field holds its resolved value (``problems``/``algorithms`` as
    :class:`Component`, ``out`` as a ``Path``; of ``seeds`` and ``seed_list`` the one in use,
    the other ``None``), so ``dataclasses.replace`` works (to switch between a count and a
    list, set the other one to ``None``). ``suites`` names registered suites
    (``problems.suite_names()``): their members are appended to ``problems`` in suite and
    member order (``problems`` defaults to the paper's problem only when no suite is given),
    and ``problem_suites`` says, per problem, which suite it came from (``""``: listed
    itself); a problem listed twice, itself or by two suites, is an error. Invalid values
    raise :class:`ConfigError` (a ``ValueError``) with the message the command line prints.
    """

    def __post_init__(self) -> None:
        put = functools.partial(object.__setattr__, self)
        pre = preset_values(_checked("preset", self.preset))
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ConfigError(f"name={self.name!r} is not allowed; {_meta('name')['remedy']}")
        put("out", results_dir() if self.out is None else Path(self.out))
        suites = _suite_names(self.suites)
        put("suites", suites)
        for kind in ("problems", "algorithms"):
            raw = getattr(self, kind)
            if raw is None:  # problems not given: the paper's, unless suites give them
                raw = [] if suites else ["paper"]
            if isinstance(raw, str | Mapping | Component) or (
                isinstance(raw, tuple) and len(raw) == 2 and isinstance(raw[1], Mapping)
            ):
                raw = [raw]  # one component given without a list
            if not isinstance(raw, list | tuple):
                raise ConfigError(
                    f"{kind}={raw!r} is not allowed; give a list of names or tables, e.g. "
                    f'{kind} = ["{"zdt1" if kind == "problems" else "nsga2"}"]'
                )
            if kind == "problems":
                raw = _own_problems(raw, self.problem_suites)
            if not raw and not (kind == "problems" and suites):
                flag = "--problem NAME or --suite" if kind == "problems" else "--algo"
                raise ConfigError(f"no {kind[:-1]} given; use {flag} NAME (see `bench list`)")
            put(kind, tuple(_component(kind[:-1], r) for r in raw))
        own = list(self.problem_components)
        members = _expand_suites(suites, own)
        put("problems", tuple(own) + tuple(c for c, _ in members))
        put("problem_suites", ("",) * len(own) + tuple(s for _, s in members))
        algs = list(self.algorithm_components)
        for i, alg in enumerate(algs):
            extra = pre.get("algorithm_options", {}).get(alg.name, {})
            if extra:
                algs[i] = Component.of(alg.name, dict(extra) | alg.options)
        put("algorithms", tuple(algs))
        every = self.problem_components
        if len(set(every)) != len(every) or len(set(self.algorithms)) != len(self.algorithms):
            raise ConfigError(
                "the same problem or algorithm (with the same options) is listed twice"
            )
        indices = _seed_indices(self.seeds, self.seed_list)
        if self.seed_list is not None:
            put("seed_list", indices)
        else:
            put("seeds", len(indices))
        put("master_seed", _checked("master_seed", self.master_seed))
        time_budget = _checked("time_budget", self.time_budget)
        put("time_budget", None if time_budget is None else float(time_budget))
        # a time-budgeted run is capped only by a budget that was asked for
        default = UNCAPPED_BUDGET if time_budget is not None else DEFAULT_BUDGET
        budget = self.budget if self.budget is not None else pre.get("budget", default)
        put("budget", _checked("budget", budget))
        put("pop", _optional_pop(self.pop if self.pop is not None else pre.get("pop")))
        put("checkpoints", _checked("checkpoints", self.checkpoints))

    def validate(self) -> Experiment:
        """Build every problem and algorithm once, so that a bad option value fails here with
        a :class:`ConfigError` naming it (and an optimiser that needs a problem's CasADi graph
        meets one that has it), not in every run; return ``self``. Constructing an
        ``Experiment`` builds nothing: :func:`~benchmark.experiments.cells.plan` calls this
        (once per experiment), and ``bench run`` before it prints anything."""
        if not self.__dict__.get("_validated"):
            _check_buildable(self)
            object.__setattr__(self, "_validated", True)
        return self

    @property
    def directory(self) -> Path:
        """``out / name``: the experiment's store."""
        return Path(self.out or ".") / self.name

    @property
    def seed_indices(self) -> tuple[int, ...]:
        """The seed indices of the campaign: ``seed_list``, else 0..seeds−1."""
        if self.seed_list is not None:
            return tuple(int(i) for i in self.seed_list)
        return tuple(range(int(self.seeds or 0)))

    @property
    def problem_components(self) -> tuple[Component, ...]:
        return tuple(_as_component(c) for c in self.problems or ())

    @property
    def algorithm_components(self) -> tuple[Component, ...]:
        return tuple(_as_component(c) for c in self.algorithms)

    @property
    def resolved_budget(self) -> int:
        return int(self.budget or 0)

    @property
    def problem_origins(self) -> tuple[tuple[Component, str], ...]:
        """Every problem with the suite it came from (``""`` when it was listed itself)."""
        suites = tuple(self.problem_suites or ())
        return tuple(zip(self.problem_components, suites, strict=True))

    def cells(self) -> list[tuple[Component, Component, int]]:
        """Every (problem, algorithm, seed index) of the campaign, in a fixed order."""
        pairs = [(p, a) for p in self.problem_components for a in self.algorithm_components]
        return [(p, a, s) for p, a in pairs for s in self.seed_indices]


def _as_component(value: Any) -> Component:
    if not isinstance(value, Component):  # only before __post_init__ has run
        raise TypeError(f"{value!r} is not a resolved component")
    return value


def _suite_names(raw: Any) -> tuple[str, ...]:
    """``suites`` as a tuple of registered suite names (a comma list is split)."""
    if raw is None:
        return ()
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list | tuple) or not all(isinstance(s, str) for s in raw):
        raise ConfigError(f'suites={raw!r} is not allowed; give suite names, e.g. suites = ["zdt"]')
    names = _split_names(raw)
    for name in names:
        try:
            plugins.resolve("suites", name)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ConfigError(f"suite(s) {', '.join(map(repr, twice))} listed twice; list each once")
    return tuple(names)


def _own_problems(raw: Sequence[Any], origins: Sequence[str] | None) -> list[Any]:
    """The problems listed themselves. An experiment made by ``dataclasses.replace`` carries
    its resolved problems, the expanded suite members among them (``problem_suites`` says
    which), and those are expanded again from ``suites``; problems given anew (a replaced
    ``problems``, not the resolved components) are all taken as listed."""
    resolved = all(isinstance(r, Component) for r in raw)
    if origins is None or len(origins) != len(raw) or not resolved:
        return list(raw)
    return [r for r, origin in zip(raw, origins, strict=True) if not origin]


def _expand_suites(suites: Sequence[str], own: Sequence[Component]) -> list[tuple[Component, str]]:
    """Every member of ``suites`` as a problem component with its suite, in suite and member
    order; a member that is also listed (or in an earlier suite) is an error naming both."""
    seen = {c: "" for c in own}
    out: list[tuple[Component, str]] = []
    for suite in suites:
        try:
            members = problems.suite_members(suite)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
        for member in members:
            try:
                comp = _component("problem", Component.of(member.problem, member.options))
            except ConfigError as exc:
                raise ConfigError(f"suite {suite!r}, member {member.label!r}: {exc}") from None
            if comp in seen:
                where = f"in suite {seen[comp]!r}" if seen[comp] else "as a problem itself"
                raise ConfigError(
                    f"problem {comp.label()} is listed twice: {where} and in suite {suite!r}; "
                    "leave out one of them"
                )
            seen[comp] = suite
            out.append((comp, suite))
    return out


def _seed_indices(seeds: Any, seed_list: Any) -> tuple[int, ...]:
    if seed_list is not None:
        if not isinstance(seed_list, str | list | tuple):
            raise ConfigError(
                f"seed list {seed_list!r} must be a list of integers >= 0 (or a string like "
                "'0,1,5')"
            )
        items = seed_list.split(",") if isinstance(seed_list, str) else list(seed_list)
        try:
            idx = tuple(int(str(s).strip()) for s in items if str(s).strip())
        except ValueError:
            raise ConfigError(
                f"seed list {seed_list!r} must be comma-separated integers >= 0, e.g. 0,1,5"
            ) from None
        if not idx or min(idx) < 0 or len(set(idx)) != len(idx):
            raise ConfigError(f"seed list {seed_list!r} must hold distinct integers >= 0")
        if seeds is not None:
            raise ConfigError(
                "give either seeds (a count) or seed_list, not both (with dataclasses.replace, "
                "set the other one to None)"
            )
        return idx
    return tuple(range(_checked("seeds", DEFAULT_SEEDS if seeds is None else seeds)))


def _check_buildable(exp: Experiment) -> None:
    """Build every component once so bad option values fail here, not in every run."""
    graphless: list[str] = []  # problems a derivative-based algorithm cannot run on
    for comp, suite in exp.problem_origins:
        build = functools.partial(problems.get_problem, comp.name, **comp.options_dict)
        try:
            built = _try_build("problem", comp, build)
        except ConfigError as exc:
            if not suite:
                raise
            raise ConfigError(f"suite {suite!r}: {exc}") from None
        if not callable(getattr(built, "casadi_function", None)):
            graphless.append(comp.name)
    _check_graphs(exp, graphless)
    for comp in exp.algorithm_components:
        opts = comp.options_dict
        if exp.pop is not None and "pop_size" not in opts:
            opts["pop_size"] = exp.pop
        _try_build("algorithm", comp, functools.partial(algorithms.create, comp.name, **opts))
        size = opts.get("pop_size", algorithms.describe(comp.name).options.get("pop_size", 1))
        if exp.budget is not None and exp.budget < size:
            raise ConfigError(
                f"budget={exp.budget} is smaller than one population of {comp.label()} "
                f"(pop_size={size}); raise --budget or lower --pop"
            )


def _check_graphs(exp: Experiment, graphless: Sequence[str]) -> None:
    """An algorithm tagged ``needs-graph`` (``ipopt-ms``) runs only on problems that offer
    their CasADi graph: name the first that does not and the registered ones that do."""
    if not graphless:
        return
    for comp in exp.algorithm_components:
        if NEEDS_GRAPH in algorithms.describe(comp.name).tags:
            qualify = [n for n in problems.names() if "graph" in problems.describe(n).tags]
            raise ConfigError(
                f"algorithm {comp.name!r} cannot run on problem {graphless[0]!r}: it offers no "
                "CasADi graph (casadi_function()); problems that qualify: "
                f"{', '.join(qualify)}; drop {comp.name!r} or the problem"
            )


def _meta(name: str) -> Mapping[str, Any]:
    """The declaration of option ``name`` (:class:`~.options.ExperimentOptions`)."""
    return _DECLARED[name].metadata


def _checked(name: str, value: Any) -> Any:
    """``value`` checked against the declared rule of option ``name``."""
    try:
        return check_value(name, value, _meta(name))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _component(kind: str, raw: Any) -> Component:
    options: Mapping[str, Any]
    if isinstance(raw, Component):
        name, options = raw.name, raw.options
    elif isinstance(raw, str):
        name, options = raw, {}
    elif isinstance(raw, tuple | list) and len(raw) == 2 and isinstance(raw[1], Mapping):
        name, options = raw[0], raw[1]
    elif isinstance(raw, Mapping):
        unknown = set(raw) - {"name", "options"}
        if unknown or "name" not in raw:
            raise ConfigError(
                f"a {kind} entry needs 'name' and optional 'options'; got keys {sorted(raw)}"
            )
        name, options = raw["name"], raw.get("options", {})
        if not isinstance(options, Mapping):
            raise ConfigError(f"{kind} {name!r}: options must be a table, got {options!r}")
    else:
        raise ConfigError(
            f"a {kind} entry must be a name, a (name, options) pair or a table; got {raw!r}"
        )
    if not isinstance(name, str):
        raise ConfigError(f"a {kind} name must be a string; got {name!r}")
    for key, value in options.items():
        if not _is_data(value):
            raise ConfigError(
                f"{kind} {name!r}: option {key}={value!r} is not a TOML/JSON value (a number, "
                "string, boolean, list or table); options are stored and hashed as data"
            )
    try:
        entry = plugins.resolve(f"{kind}s", name)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    bad = sorted(set(options) - set(entry.options))
    if bad:
        raise ConfigError(
            f"{kind} {name!r} has no option(s) {', '.join(map(repr, bad))}; valid options: {', '.join(entry.options) or '(none)'}"
        )
    return Component.of(name, options)


def _is_data(value: Any) -> bool:
    """Whether ``value`` is plain data that survives a round trip through JSON."""
    if value is None or isinstance(value, str | int | float | bool | np.generic):
        return True
    if isinstance(value, list | tuple):
        return all(_is_data(v) for v in value)
    if isinstance(value, Mapping):
        return all(isinstance(k, str) and _is_data(v) for k, v in value.items())
    return False


def _split_names(values: Sequence[str] | None) -> list[str]:
    out: list[str] = []
    for v in values or []:
        out += [s.strip() for s in v.split(",") if s.strip()]
    return out


def load_toml(path: Path) -> dict[str, Any]:
    """Read an experiment file; errors name the file and the problem."""
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None
    single = ("suite", "suite_file")  # one entry of suites each, by name or by file
    unknown = sorted(set(data) - set(TOML_KEYS) - set(single))
    if unknown:
        raise ConfigError(
            f"config file {str(path)!r}: unknown key(s) {', '.join(unknown)}; valid: "
            f"{', '.join(sorted([*TOML_KEYS, *single]))}"
        )
    given = [key for key in single if key in data]
    if given:
        if "suites" in data or len(given) > 1:
            raise ConfigError(
                f'config file {str(path)!r}: give one of suite = "NAME", suite_file = '
                '"FILE" or suites = [...], not several'
            )
        suite = data.pop(given[0])
        if not isinstance(suite, str):
            raise ConfigError(
                f"config file {str(path)!r}: {given[0]} = {suite!r} must be one name; use "
                'suites = ["A", "B"] for several'
            )
        data["suites"] = [suite]
    return data


def build_experiment(
    file: Mapping[str, Any] | None = None, *, source: str = "command line", **flags: Any
) -> Experiment:
    """Merge a parsed TOML mapping with command-line values (which win; ``None`` = not given)
    into a validated :class:`Experiment`. ``flags`` are keyed by the experiment's declared
    options (:data:`TOML_KEYS`); ``problems``, ``suites`` and ``algorithms`` are the repeated
    flags' values, each a name or a comma list. Suites given as flags are added to the file's
    (a suite in both is listed once); problems given as flags replace the file's."""
    unknown = sorted(set(flags) - set(TOML_KEYS))
    if unknown:
        raise TypeError(f"build_experiment: unknown option(s) {unknown}; valid: {list(TOML_KEYS)}")
    merged = dict(file or {})
    if flags.get("seeds") is not None and flags.get("seed_list") is not None:
        raise ConfigError("give either --seeds N or --seed-list, not both")
    if flags.get("seeds") is not None or flags.get("seed_list") is not None:
        merged.pop("seeds", None)  # a flag replaces the file's seed choice
        merged.pop("seed_list", None)
    for kind in ("problems", "algorithms", "suites"):
        if flags.get(kind) is not None:
            flags[kind] = _split_names(flags[kind]) or None
    if flags.get("suites") is not None and merged.get("suites") is not None:
        file_suites = _split_names(_as_list(merged["suites"]))
        flags["suites"] = file_suites + [s for s in flags["suites"] if s not in file_suites]
    merged |= {k: v for k, v in flags.items() if v is not None}
    return Experiment(**merged, source=source)


def _as_list(value: Any) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
        return list(value)
    raise ConfigError(f'suites={value!r} is not allowed; give suite names, e.g. suites = ["zdt"]')


def _try_build(kind: str, comp: Component, build: Callable[[], object]) -> object:
    """Build a component once and return it; any failure is a configuration error naming it."""
    try:
        return build()
    except (ValueError, TypeError) as exc:
        text = str(exc)  # the registries' messages already name the entry
        named = text.startswith(f"{kind} {comp.name!r}")
        raise ConfigError(text if named else f"{kind} {comp.label()}: {text}") from None
    except Exception as exc:  # a plug-in's factory may raise anything: name it, don't crash
        raise ConfigError(
            f"{kind} {comp.label()}: the factory raised {type(exc).__name__}: {exc}"
        ) from None


def _optional_pop(value: Any) -> int | None:
    """``pop``: ``None`` (each algorithm's own) or a population size (:data:`POP_SIZE`)."""
    try:
        return None if value is None else check_pop_size(value, "pop")
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def run_seed(master_seed: int, index: int) -> int:
    """The integer seed pymoo gets for seed index ``index``: SeedSequence(master, spawn_key=(index,))."""
    return int(
        np.random.SeedSequence(master_seed, spawn_key=(index,)).generate_state(1, dtype=np.uint32)[
            0
        ]
    )
