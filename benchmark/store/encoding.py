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
    return value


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


@dataclass
class RunResult:
    """Everything one run produced, ready to be stored."""

    key: str
    config: dict[str, Any]
    status: str  # "ok" or "error"
    error: str | None = None
    x: np.ndarray | None = None
    f: np.ndarray | None = None
    g: np.ndarray | None = None
    snapshots: list[tuple[int, np.ndarray]] = field(default_factory=list)
    counts: dict[str, float] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)
    started: float = 0.0
    finished: float = 0.0
