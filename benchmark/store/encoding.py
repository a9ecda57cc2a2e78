"""How configurations and results are encoded in the store: JSON values, labels, keys.

Everything here is plain data handling shared by the writers (experiments) and the readers
(analysis, figures, the Python API) of the run store.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """``value`` with dataclasses, tuples and NumPy scalars turned into JSON types."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable(dataclasses.asdict(value))
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, str | int | float | bool):
        return value
    # an object default (e.g. a pymoo operator of a plug-in's signature): its type is stable
    # across processes, its repr (with a memory address) is not
    return f"<{type(value).__module__}.{type(value).__qualname__}>"


def as_tuples(value: Any) -> Any:
    """JSON lists back into the tuples the registries expect (recursively; mappings kept)."""
    if isinstance(value, list | tuple):
        return tuple(as_tuples(v) for v in value)
    if isinstance(value, Mapping):
        return {k: as_tuples(v) for k, v in value.items()}
    return value


def format_label(name: str, options: Mapping[str, Any]) -> str:
    """``name[k=v,...]`` with the options sorted and JSON-encoded; just ``name`` if none."""
    if not options:
        return name
    return name + "[" + ",".join(f"{k}={json.dumps(v)}" for k, v in sorted(options.items())) + "]"


def config_key(config: Mapping[str, Any]) -> str:
    """16 hex digits of SHA-256 over the canonical JSON of a run's identity."""
    blob = json.dumps(config, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class ComponentConfig:
    """A problem or algorithm of one run.

    ``options`` are what the user gave (the run is built from them), ``resolved`` every value
    in force (hashed into the key, so spelling out a default is the same run), ``label`` the
    name plus the resolved values that differ from the defaults, ``plugin`` where a plug-in's
    code came from (import path, distribution, version, SHA-256 of its source file; ``None``
    for built-ins), ``facts`` the registry entry's facts the analysis needs (for problems:
    ``analytic_front``, ``objectives``), so that a report never needs the plug-in's code
    unless it must compute an analytic front. Neither ``label`` nor ``facts`` is hashed.
    """

    name: str
    label: str
    options: Mapping[str, Any]
    resolved: Mapping[str, Any]
    plugin: Mapping[str, Any] | None = None
    facts: Mapping[str, Any] | None = None

    def identity(self) -> dict[str, Any]:
        """What the run key hashes: name and resolved values, plus the plug-in's version and
        source hash (a built-in's identity is exactly what it was before plug-ins existed)."""
        ident: dict[str, Any] = {"name": self.name, "resolved": dict(self.resolved)}
        if self.plugin is not None:
            ident["plugin"] = {k: self.plugin.get(k) for k in ("version", "source_sha256")}
        return ident

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "name": self.name,
            "label": self.label,
            "options": dict(self.options),
            "resolved": dict(self.resolved),
        }
        if self.plugin is not None:
            out["plugin"] = dict(self.plugin)
        if self.facts is not None:
            out["facts"] = dict(self.facts)
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any], skip: tuple[str, ...] = ()) -> ComponentConfig:
        options = dict(data.get("options", {}))
        label = data.get("label")
        if label is None:  # records written before labels were stored: name + user options
            label = format_label(
                str(data["name"]), {k: v for k, v in options.items() if k not in skip}
            )
        return cls(
            name=str(data["name"]),
            label=str(label),
            options=options,
            resolved=dict(data.get("resolved", {})),
            plugin=data.get("plugin"),
            facts=data.get("facts"),
        )


@dataclass(frozen=True)
class RunConfig:
    """The full, resolved configuration of one run, as stored in ``record.json["config"]``.

    ``seed_master``/``seed_index``/``run_seed``: the experiment's master seed, the seed index
    and the integer seed pymoo gets; ``checkpoints``: evaluation counts of the archive
    snapshots; ``execution``: options that change how, not what, is computed (not hashed);
    ``time_budget``: seconds of the run's own clock after which it stops at its next
    generation boundary (``budget`` then caps its evaluations), ``None`` for a run that the
    evaluation budget ends (hashed only when set, so such runs keep their keys).
    """

    problem: ComponentConfig
    algorithm: ComponentConfig
    seed_master: int
    seed_index: int
    run_seed: int
    budget: int
    checkpoints: tuple[int, ...]
    execution: Mapping[str, Any] = field(default_factory=dict)
    time_budget: float | None = None

    def key(self) -> str:
        """Hash of the run's identity: components, seed, budget, checkpoints (and the time
        budget, when there is one)."""
        identity: dict[str, Any] = {
            "problem": self.problem.identity(),
            "algorithm": self.algorithm.identity(),
            "seed": self._seed(),
            "budget": self.budget,
            "checkpoints": list(self.checkpoints),
        }
        if self.time_budget is not None:
            identity["time_budget"] = self.time_budget
        return config_key(identity)

    def _seed(self) -> dict[str, int]:
        return {"master": self.seed_master, "index": self.seed_index, "run_seed": self.run_seed}

    def to_json(self) -> dict[str, Any]:
        return {
            "problem": self.problem.to_json(),
            "algorithm": self.algorithm.to_json(),
            "seed": self._seed(),
            "budget": self.budget,
            "checkpoints": list(self.checkpoints),
            "execution": dict(self.execution),
        } | ({} if self.time_budget is None else {"time_budget": self.time_budget})

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RunConfig:
        seed = data["seed"]
        return cls(
            problem=ComponentConfig.from_json(data["problem"]),
            algorithm=ComponentConfig.from_json(data["algorithm"], skip=("pop_size",)),
            seed_master=int(seed["master"]),
            seed_index=int(seed["index"]),
            run_seed=int(seed["run_seed"]),
            budget=int(data["budget"]),
            checkpoints=tuple(int(c) for c in data["checkpoints"]),
            execution=dict(data.get("execution", {})),
            time_budget=None if data.get("time_budget") is None else float(data["time_budget"]),
        )


@dataclass
class RunResult:
    """Everything one run produced, ready to be stored.

    ``archive_log``: (entered, dominated, X, F, G) of every point that entered the archive
    (see :mod:`benchmark.store.archive`; ``None`` when the run kept no log), ``batch_log``:
    per ``evaluate`` call the cumulative evaluations, evaluation seconds and seconds since the
    optimiser started, (b,) each.

    Not stored (for in-process studies): ``reported_f``, the feasible front the algorithm
    itself reports (F of pymoo's ``res.opt``, (k, n_obj)); ``batches``, one (start time in
    ``time.perf_counter`` seconds, evaluation seconds, rows) per ``evaluate`` call; and
    ``algorithm``, the finished pymoo algorithm when asked for.
    """

    key: str
    config: RunConfig
    status: str  # "ok" or "error"
    error: str | None = None
    x: np.ndarray | None = None
    f: np.ndarray | None = None
    g: np.ndarray | None = None
    snapshots: list[tuple[int, np.ndarray]] = field(default_factory=list)
    #: (X, F, G) of the last evaluated batch, feasible or not (for a swarm: its last flight)
    last_batch: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    archive_log: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    batch_log: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    counts: dict[str, float] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)
    started: float = 0.0
    finished: float = 0.0
    reported_f: np.ndarray | None = None
    batches: list[tuple[float, float, int]] = field(default_factory=list)
    algorithm: Any = None
