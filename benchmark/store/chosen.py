"""Which stored runs an experiment's results read: those of its last configuration (or the
keys asked for), never a damaged one silently, and the runs that raised."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .encoding import RunConfig
from .integrity import RunCheck
from .runs import RunStore, StoreError


@dataclass(frozen=True)
class Chosen:
    """The runs chosen from a store: the finished runs' ``keys`` (in order) and their
    ``checks``, the ``damaged`` runs left out, the keys whose checksum is not recorded
    (``unverified``) and the configurations of the runs that raised (``failed``)."""

    keys: list[str]
    checks: dict[str, RunCheck]
    damaged: list[RunCheck]
    unverified: list[str]
    failed: list[RunConfig]


def current_keys(root: Path) -> list[str] | None:
    """Keys of the cells of the last ``bench run`` on this experiment (from experiment.json),
    or ``None`` if unknown (then every stored run is reported)."""
    path = root / "experiment.json"
    try:
        text = path.read_text()
    except OSError:
        return None
    try:
        data = json.loads(text)
    except ValueError:
        data = None
    if not isinstance(data, dict):  # damaged: reading every stored run could mix budgets
        raise StoreError(
            f"{str(path)!r} is damaged, so which runs belong to the experiment is unknown; "
            "run its `bench run` command again (stored runs are kept) to rewrite it"
        )
    cells = data.get("cells")
    return list(cells) if isinstance(cells, list) else None


def choose(
    store: RunStore,
    directory: Path,
    keys: Sequence[str] | None = None,
    *,
    all_runs: bool = False,
    skip_damaged: bool = False,
) -> Chosen:
    """The runs of the experiment under ``directory``: by default the cells of its last
    ``bench run`` (:func:`current_keys`), else ``keys``, or with ``all_runs`` every stored
    run. A damaged run raises :class:`StoreError` naming it and the remedy, or with
    ``skip_damaged`` is left out (and listed)."""
    stored = set(store.keys())
    wanted = None if all_runs else (list(keys) if keys is not None else current_keys(directory))
    chosen = sorted(stored) if wanted is None else [k for k in wanted if k in stored]
    # never mix damaged and good data: refuse, or leave the damaged runs out and say so
    checks = [store.check(k, parse=False) for k in chosen]
    damaged = [c for c in checks if c.damaged]
    if damaged and not skip_damaged:
        lines = "\n  ".join(c.line() for c in damaged)
        raise StoreError(
            f"{len(damaged)} damaged run(s) under {str(directory)!r}:\n  {lines}\n"
            "run `bench verify --repair` (moves them to quarantine/; the next `bench run` "
            "computes them again), or report without them with --skip-damaged"
        )
    bad = {c.key for c in damaged}
    stored -= bad
    # runs that raised: no front, but they count (as the worst value) in every statistic
    missing = (
        [e["key"] for e in store.errors()]
        if wanted is None
        else [k for k in wanted if k not in stored]
    )
    failed = []
    for key in missing:
        record = store.error(key)
        if record is not None and key not in stored:
            failed.append(RunConfig.from_json(record["config"]))
    return Chosen(
        keys=[k for k in chosen if k not in bad],
        checks={c.key: c for c in checks if not c.damaged},
        damaged=damaged,
        unverified=[c.key for c in checks if c.status == "unverified"],
        failed=failed,
    )
