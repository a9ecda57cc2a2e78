"""The cells of an experiment: one (problem, algorithm, seed) each, with its full resolved
configuration, its run key and its labels.

A cell's key hashes the resolved configuration (:meth:`~benchmark.store.RunConfig.key`), so a
default spelled out gives the same record; labels name a component by what differs from its
registry entry's defaults, and are made distinct where two configurations of one experiment
would otherwise share one.
"""

from __future__ import annotations

import collections
import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import problems

from .. import plugins
from ..store import ComponentConfig, RunConfig, format_label, jsonable
from .component import Component
from .config import Experiment, run_seed
from .runner import checkpoint_schedule


def _label(
    name: str, resolved: dict[str, Any], defaults: Mapping[str, Any], skip: tuple[str, ...] = ()
) -> str:
    """``name`` plus the resolved options that differ from the entry's defaults."""
    diff = {k: v for k, v in resolved.items() if k not in skip and jsonable(defaults.get(k)) != v}
    return format_label(name, diff)


def _resolved_problem(problem: Component, entry: Any) -> dict[str, Any]:
    """Every setting of the built problem (defaults included, derived ones as built)."""
    built = problems.get_problem(problem.name, **problem.options_dict)
    configuration = getattr(built, "configuration", None)  # a robot problem's whole identity
    if isinstance(configuration, dict):
        return dict(jsonable(configuration))
    execution = entry.execution_options
    defaults = {k: v for k, v in entry.options.items() if k not in execution}
    user = {k: v for k, v in problem.options_dict.items() if k not in execution}
    resolved = defaults | user
    for attr in ("n_var", "n_obj"):
        if attr in resolved:
            resolved[attr] = int(getattr(built, attr))
    return dict(jsonable(resolved))


def _component_config(
    kind: str, comp: Component, resolved: dict[str, Any], user: dict[str, Any], entry: Any
) -> ComponentConfig:
    defaults = {k: v for k, v in entry.options.items() if k not in entry.execution_options}
    # a problem's derived identity (e.g. its URDF's hash) is in the key, not in the label
    skip = (
        ("pop_size",) if kind == "algorithms" else tuple(k for k in resolved if k not in defaults)
    )
    facts = None
    if kind == "problems":
        facts = {"analytic_front": entry.analytic_front, "objectives": list(entry.objectives)}
    return ComponentConfig(
        name=comp.name,
        label=_label(comp.name, resolved, defaults, skip=skip),
        options=jsonable(user),
        resolved=resolved,
        plugin=plugins.provenance(kind, comp.name),
        facts=facts,
    )


def resolve_cell(exp: Experiment, problem: Component, algorithm: Component, seed: int) -> RunConfig:
    """The full configuration of one run. The key hashes the resolved values, so spelling
    out a default gives the same record, and leaves out the execution options (for the robot
    problems: backend, threads, cache), which change how, not what, is computed."""
    p_entry = plugins.resolve("problems", problem.name)
    a_entry = plugins.resolve("algorithms", algorithm.name)
    p_opts = problem.options_dict
    execution = {k: p_opts.pop(k) for k in p_entry.execution_options if k in p_opts}
    a_user = algorithm.options_dict
    if exp.pop is not None and "pop_size" not in a_user:
        a_user["pop_size"] = exp.pop
    a_execution = {k: a_user[k] for k in a_entry.execution_options if k in a_user}
    a_defaults = {k: v for k, v in a_entry.options.items() if k not in a_entry.execution_options}
    a_resolved = dict(
        jsonable(a_defaults | {k: v for k, v in a_user.items() if k not in a_execution})
    )
    pop = int(a_resolved["pop_size"])
    return RunConfig(
        problem=_component_config(
            "problems", problem, _resolved_problem(problem, p_entry), p_opts, p_entry
        ),
        algorithm=_component_config("algorithms", algorithm, a_resolved, a_user, a_entry),
        seed_master=exp.master_seed,
        seed_index=seed,
        run_seed=run_seed(exp.master_seed, seed),
        budget=exp.resolved_budget,
        checkpoints=tuple(checkpoint_schedule(pop, exp.resolved_budget, exp.checkpoints).tolist()),
        execution=jsonable(execution),
        time_budget=exp.time_budget,
    )


@dataclass(frozen=True)
class Cell:
    """One run of an experiment: its key (:meth:`~benchmark.store.RunConfig.key`) and its
    resolved configuration."""

    key: str
    config: RunConfig

    @property
    def label(self) -> str:
        """``problem label/algorithm label/seed i``, as the progress line and errors name it."""
        c = self.config
        return f"{c.problem.label}/{c.algorithm.label}/seed {c.seed_index}"


def plan(exp: Experiment) -> list[Cell]:
    """Every (problem, algorithm, seed) cell of the experiment with its key, once its
    components are known to build (:meth:`Experiment.validate`)."""
    exp.validate()
    configs = distinct_labels([resolve_cell(exp, p, a, s) for p, a, s in exp.cells()])
    return [Cell(cfg.key(), cfg) for cfg in configs]


def distinct_labels(configs: list[RunConfig]) -> list[RunConfig]:
    """Algorithm labels leave out ``pop_size`` (usually one for the whole experiment); two
    configurations that differ only there get it in their labels, so that tables and
    statistics never merge them (the configurations that need no change are returned as
    they are)."""
    seen: dict[tuple[str, str], set[str]] = collections.defaultdict(set)
    for cfg in configs:
        seen[(cfg.problem.label, cfg.algorithm.label)].add(
            json.dumps(cfg.algorithm.identity(), sort_keys=True)
        )
    out = []
    for cfg in configs:
        if len(seen[(cfg.problem.label, cfg.algorithm.label)]) > 1:
            entry = plugins.resolve("algorithms", cfg.algorithm.name)
            defaults = {k: v for k, v in entry.options.items() if k not in entry.execution_options}
            # pop_size tells them apart, so it is named even where it is the default
            defaults.pop("pop_size", None)
            label = _label(cfg.algorithm.name, dict(cfg.algorithm.resolved), defaults)
            cfg = dataclasses.replace(
                cfg, algorithm=dataclasses.replace(cfg.algorithm, label=label)
            )
        out.append(cfg)
    return out
