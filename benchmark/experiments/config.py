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

    [[problems]]
    name = "paper"
    options = { n_steps = 400 }

    [[algorithms]]
    name = "mopso"
    options = { archive_size = 200 }
"""

from __future__ import annotations

import functools
import json
import os
import re
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import algorithms
import problems

from .. import plugins
from ..store import as_tuples, format_label, jsonable


def default_results_dir() -> Path:
    """Where outputs go unless the user says otherwise: ``$TRAJBENCH_RESULTS``, else the
    project's own ``results/`` folder when running from a checkout, else ``./results``."""
    env = os.environ.get("TRAJBENCH_RESULTS")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parent.parent
    if (checkout / "results").is_dir() and (checkout / "pyproject.toml").is_file():
        return checkout / "results"
    return Path("results")


class ConfigError(ValueError):
    """Invalid experiment configuration (the message names the value and the fix)."""


@dataclass(frozen=True)
class Component:
    """A problem or algorithm by registry name with user options, kept as canonical JSON so
    that components are hashable whatever the option values (lists, tables)."""

    name: str
    options_json: str = "{}"

    @classmethod
    def of(cls, name: str, options: Mapping[str, Any] | None = None) -> Component:
        return cls(name, json.dumps(jsonable(dict(options or {})), sort_keys=True))

    @property
    def options(self) -> dict[str, Any]:
        """The options as JSON values (lists, not tuples)."""
        return dict(json.loads(self.options_json))

    @property
    def options_dict(self) -> dict[str, Any]:
        """The options as the registries take them (tuples)."""
        return {k: as_tuples(v) for k, v in self.options.items()}

    def label(self) -> str:
        return format_label(self.name, self.options)


@dataclass(frozen=True)
class Experiment:
    """Everything that defines a campaign; see the module docstring for the TOML form."""

    name: str = "default"
    out: Path = field(default_factory=default_results_dir)
    problems: tuple[Component, ...] = (Component("paper"),)
    algorithms: tuple[Component, ...] = (Component("mopso"),)
    seeds: tuple[int, ...] = tuple(range(10))
    master_seed: int = 0
    budget: int = 20_000
    pop: int | None = None
    checkpoints: int = 20
    preset: str | None = None
    source: str = field(default="command line", compare=False)

    @property
    def directory(self) -> Path:
        return self.out / self.name

    def cells(self) -> list[tuple[Component, Component, int]]:
        return [(p, a, s) for p in self.problems for a in self.algorithms for s in self.seeds]


#: ``--preset paper``: the paper's scale (n_P = 1000, n_R = 1500); the paper gives no iteration
#: count, 100 flights of the swarm are our choice.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "pop": 1000,
        "budget": 101_000,
        "algorithm_options": {
            name: {"archive_size": 1500} for name in ("mopso", "mopso-hv", "mopso-cd")
        },
    },
}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")


def _int(value: Any, what: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigError(
            f"{what}={value!r} is not an integer; give a whole number in [{lo}, {hi}]"
        )
    if not lo <= int(value) <= hi:
        raise ConfigError(f"{what}={value!r} is out of range; allowed: {lo}..{hi}")
    return int(value)


def _component(kind: str, raw: Any) -> Component:
    if isinstance(raw, str):
        name, options = raw, {}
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
        raise ConfigError(f"a {kind} entry must be a name or a table; got {raw!r}")
    if not isinstance(name, str):
        raise ConfigError(f"a {kind} name must be a string; got {name!r}")
    try:
        entry = plugins.resolve(f"{kind}s", name)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    bad = sorted(set(options) - set(entry.options))
    if bad:
        raise ConfigError(
            f"{kind} {name!r} has no option(s) {', '.join(map(repr, bad))}; valid options: {', '.join(entry.options)}"
        )
    return Component.of(name, options)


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
    known = {
        "name",
        "out",
        "budget",
        "pop",
        "seeds",
        "seed_list",
        "master_seed",
        "checkpoints",
        "problems",
        "algorithms",
        "preset",
    }
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(
            f"config file {str(path)!r}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(sorted(known))}"
        )
    return data


def build_experiment(
    file: Mapping[str, Any] | None = None,
    *,
    name: str | None = None,
    out: str | None = None,
    problem_names: Sequence[str] | None = None,
    algorithm_names: Sequence[str] | None = None,
    seeds: int | None = None,
    seed_list: str | Sequence[int] | None = None,
    master_seed: int | None = None,
    budget: int | None = None,
    pop: int | None = None,
    checkpoints: int | None = None,
    preset: str | None = None,
    source: str = "command line",
) -> Experiment:
    """Merge a parsed TOML mapping with command-line values (which win) and validate."""
    f = dict(file or {})
    preset = preset if preset is not None else f.get("preset")
    if preset is not None and preset not in PRESETS:
        raise ConfigError(f"preset={preset!r} is unknown; valid presets: {', '.join(PRESETS)}")
    pre = PRESETS.get(preset or "", {})

    exp_name = name if name is not None else f.get("name", "default")
    if not isinstance(exp_name, str) or not _NAME.match(exp_name):
        raise ConfigError(
            f"name={exp_name!r} is not allowed; use 1-64 letters, digits, '.', '_' or '-'"
        )
    out_dir = (
        Path(out) if out is not None else Path(f["out"]) if "out" in f else default_results_dir()
    )

    cli_problems = _split_names(problem_names)
    raw_problems: list[Any] = cli_problems or list(f.get("problems", ["paper"]))
    cli_algs = _split_names(algorithm_names)
    raw_algs: list[Any] = cli_algs or list(f.get("algorithms", ["mopso"]))
    if not raw_problems:
        raise ConfigError("no problem given; use --problem NAME (see `bench list`)")
    if not raw_algs:
        raise ConfigError("no algorithm given; use --algo NAME (see `bench list`)")
    probs = tuple(_component("problem", p) for p in raw_problems)
    algs = list(_component("algorithm", a) for a in raw_algs)
    for i, alg in enumerate(algs):
        extra = pre.get("algorithm_options", {}).get(alg.name, {})
        if extra:
            algs[i] = Component.of(alg.name, dict(extra) | alg.options)
    if len(set(probs)) != len(probs) or len(set(algs)) != len(algs):
        raise ConfigError("the same problem or algorithm (with the same options) is listed twice")

    if seeds is not None and seed_list is not None:
        raise ConfigError("give either --seeds N or --seed-list, not both")
    if seed_list is None and seeds is None:
        seed_list = f.get("seed_list")
        seeds = f.get("seeds") if seed_list is None else None
    if seed_list is not None:
        items = seed_list.split(",") if isinstance(seed_list, str) else list(seed_list)
        try:
            idx = tuple(int(str(s).strip()) for s in items if str(s).strip())
        except ValueError:
            raise ConfigError(
                f"seed list {seed_list!r} must be comma-separated integers >= 0, e.g. 0,1,5"
            ) from None
        if not idx or min(idx) < 0 or len(set(idx)) != len(idx):
            raise ConfigError(f"seed list {seed_list!r} must hold distinct integers >= 0")
    else:
        n = _int(10 if seeds is None else seeds, "seeds", 1, 100_000)
        idx = tuple(range(n))

    exp = Experiment(
        name=exp_name,
        out=out_dir,
        problems=probs,
        algorithms=tuple(algs),
        seeds=idx,
        master_seed=_int(
            master_seed if master_seed is not None else f.get("master_seed", 0),
            "master_seed",
            0,
            2**63 - 1,
        ),
        budget=_int(
            budget if budget is not None else f.get("budget", pre.get("budget", 20_000)),
            "budget",
            1,
            10**12,
        ),
        pop=_optional_pop(pop if pop is not None else f.get("pop", pre.get("pop"))),
        checkpoints=_int(
            checkpoints if checkpoints is not None else f.get("checkpoints", 20),
            "checkpoints",
            1,
            10_000,
        ),
        preset=preset,
        source=source,
    )
    for comp in exp.problems:  # build once so bad option values fail here, not in every run
        _try_build(
            "problem", comp, functools.partial(problems.get_problem, comp.name, **comp.options_dict)
        )
    for comp in exp.algorithms:
        opts = comp.options_dict
        if exp.pop is not None and "pop_size" not in opts:
            opts["pop_size"] = exp.pop
        _try_build("algorithm", comp, functools.partial(algorithms.create, comp.name, **opts))
        size = opts.get("pop_size", algorithms.describe(comp.name).options.get("pop_size", 1))
        if exp.budget < size:
            raise ConfigError(
                f"budget={exp.budget} is smaller than one population of {comp.label()} "
                f"(pop_size={size}); raise --budget or lower --pop"
            )
    return exp


def _try_build(kind: str, comp: Component, build: Callable[[], object]) -> None:
    """Build a component once; any failure is a configuration error naming it."""
    try:
        build()
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{kind} {comp.label()}: {exc}") from None
    except Exception as exc:  # a plug-in's factory may raise anything: name it, don't crash
        raise ConfigError(
            f"{kind} {comp.label()}: the factory raised {type(exc).__name__}: {exc}"
        ) from None


def _optional_pop(value: Any) -> int | None:
    return None if value is None else _int(value, "pop", 2, 10_000_000)


def run_seed(master_seed: int, index: int) -> int:
    """The integer seed pymoo gets for seed index ``index``: SeedSequence(master, spawn_key=(index,))."""
    return int(
        np.random.SeedSequence(master_seed, spawn_key=(index,)).generate_state(1, dtype=np.uint32)[
            0
        ]
    )
