"""Running an experiment: resolve its cells, skip the stored ones, run the rest locally or on
a Dask cluster, store each result as it arrives.

Seeds: seed index i of an experiment gets the pymoo seed ``SeedSequence(master, spawn_key=(i,))``
(:func:`~benchmark.experiment.run_seed`); pymoo draws every algorithm's initial population
first from that seed, so with equal population sizes all algorithms start from the same
points (common random numbers); a smaller population (MOEA/D's Das–Dennis count) gets the
first rows of the same draw.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import contextlib
import dataclasses
import multiprocessing as mp
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

import algorithms
import problems

from ..store import RunResult, RunStore, config_key, format_label, jsonable
from .config import Component, Experiment, run_seed
from .runner import checkpoint_schedule, execute

#: problem options that change how, not what, is computed: passed to the run, not hashed
EXECUTION_OPTIONS = ("threads", "cache_dir", "backend")


def _label(
    name: str, resolved: dict[str, Any], defaults: dict[str, Any], skip: tuple[str, ...] = ()
) -> str:
    """``name`` plus the resolved options that differ from the entry's defaults."""
    diff = {k: v for k, v in resolved.items() if k not in skip and jsonable(defaults.get(k)) != v}
    return format_label(name, diff)


def _resolved_problem(problem: Component) -> dict[str, Any]:
    """Every setting of the built problem (defaults included, derived ones as built)."""
    built = problems.get_problem(problem.name, **problem.options_dict)
    settings = getattr(built, "settings", None)
    if settings is not None and hasattr(settings, "as_dict"):
        return dict(jsonable(settings.as_dict()))
    entry = problems.describe(problem.name).options
    defaults = {k: v for k, v in entry.items() if k not in EXECUTION_OPTIONS}
    user = {k: v for k, v in problem.options_dict.items() if k not in EXECUTION_OPTIONS}
    resolved = defaults | user
    for attr in ("n_var", "n_obj"):
        if attr in resolved:
            resolved[attr] = int(getattr(built, attr))
    return dict(jsonable(resolved))


def resolve_cell(
    exp: Experiment, problem: Component, algorithm: Component, seed: int
) -> dict[str, Any]:
    """The full configuration of one run (JSON-ready). ``options`` are what the user gave
    (the run is built from them), ``resolved`` every value in force; the key hashes the
    resolved values, so spelling out a default gives the same record, and leaves out the
    ``execution`` options (backend, threads, cache), which change how, not what, is computed."""
    p_opts = problem.options_dict
    execution = {k: p_opts.pop(k) for k in EXECUTION_OPTIONS if k in p_opts}
    p_entry = problems.describe(problem.name).options
    p_defaults = {k: v for k, v in p_entry.items() if k not in EXECUTION_OPTIONS}
    a_user = algorithm.options_dict
    if exp.pop is not None and "pop_size" not in a_user:
        a_user["pop_size"] = exp.pop
    a_defaults = dict(algorithms.describe(algorithm.name).options)
    p_resolved = _resolved_problem(problem)
    a_resolved = dict(jsonable(a_defaults | a_user))
    pop = int(a_resolved["pop_size"])
    return {
        "problem": {
            "name": problem.name,
            "label": _label(problem.name, p_resolved, p_defaults),
            "options": jsonable(p_opts),
            "resolved": p_resolved,
        },
        "algorithm": {
            "name": algorithm.name,
            "label": _label(algorithm.name, a_resolved, a_defaults, skip=("pop_size",)),
            "options": jsonable(a_user),
            "resolved": a_resolved,
        },
        "seed": {
            "master": exp.master_seed,
            "index": seed,
            "run_seed": run_seed(exp.master_seed, seed),
        },
        "budget": exp.budget,
        "checkpoints": checkpoint_schedule(pop, exp.budget, exp.checkpoints).tolist(),
        "execution": jsonable(execution),
    }


def run_key(config: dict[str, Any]) -> str:
    """Hash of the run's identity: names and resolved values, seed, budget, checkpoints."""
    identity = {
        "problem": {k: config["problem"][k] for k in ("name", "resolved")},
        "algorithm": {k: config["algorithm"][k] for k in ("name", "resolved")},
        **{k: config[k] for k in ("seed", "budget", "checkpoints")},
    }
    return config_key(identity)


@dataclass(frozen=True)
class Cell:
    key: str
    config: dict[str, Any]

    @property
    def label(self) -> str:
        c = self.config
        return f"{c['problem']['name']}/{c['algorithm']['name']}/seed {c['seed']['index']}"


def plan(exp: Experiment) -> list[Cell]:
    """Every (problem, algorithm, seed) cell of the experiment with its key."""
    out = []
    for p, a, s in exp.cells():
        cfg = resolve_cell(exp, p, a, s)
        out.append(Cell(run_key(cfg), cfg))
    return out


class Progress:
    """One status line on a terminal: done/total, errors, the best value of each objective
    found so far (the ideal point of all stored fronts), the last run, ETA."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total = total
        self.enabled = enabled
        self.done = 0
        self.errors = 0
        self.best: dict[str, np.ndarray] = {}
        self.start = time.perf_counter()

    def update(self, cell: Cell, result: RunResult) -> None:
        self.done += 1
        self.errors += result.status != "ok"
        problem = str(cell.config["problem"].get("label", cell.config["problem"]["name"]))
        if result.f is not None and len(result.f):
            low = result.f.min(axis=0)
            seen = self.best.get(problem)
            self.best[problem] = low if seen is None else np.minimum(seen, low)
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done)
        last = f"front {result.counts.get('front_size', 0)}" if result.status == "ok" else "ERROR"
        seen = self.best.get(problem)
        best = "–" if seen is None else "(" + ", ".join(f"{v:.3g}" for v in seen) + ")"
        line = (
            f"\r[{self.done}/{self.total}] {self.errors} error(s) | best f of {problem} so far {best} "
            f"| last {cell.label}: {last} | elapsed {_fmt(elapsed)}, ETA {_fmt(eta)}"
        )
        sys.stderr.write(line.ljust(120)[:200])
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and self.done:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _fmt(seconds: float) -> str:
    m, s = divmod(int(seconds + 0.5), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


@dataclass
class CampaignSummary:
    total: int
    skipped_done: int
    skipped_busy: int
    ran: int
    errors: int
    seconds: float


def run_campaign(
    exp: Experiment,
    jobs: int = 1,
    scheduler: Any = None,
    progress: bool = False,
    on_result: Callable[[Cell, RunResult], None] | None = None,
) -> CampaignSummary:
    """Run every cell of ``exp`` not yet in its store; see the module docstring.

    Cells are claimed one by one just before they start (a per-key lock), so several
    ``bench run`` processes on one store share the work; each result is stored as it arrives.
    ``scheduler`` is a Dask scheduler address or a ``distributed.Client``.
    """
    store = RunStore(exp.directory)
    store.ensure_writable()
    cells = plan(exp)
    store.write_experiment(jsonable(dataclasses.asdict(exp)) | {"cells": [c.key for c in cells]})
    pending = collections.deque(c for c in cells if not store.done(c.key))
    start = time.perf_counter()
    bar = Progress(len(pending), progress)
    ran = errors = busy = 0
    skipped = len(cells) - len(pending)
    threads = 1 if (jobs > 1 or scheduler) else None
    with _backend(jobs, scheduler) as backend:
        inflight: dict[Any, tuple[Cell, Any]] = {}
        while pending or inflight:
            while pending and len(inflight) < backend.capacity:
                cell = pending.popleft()
                if store.done(cell.key):  # finished by another process meanwhile
                    skipped += 1
                    continue
                lock = store.try_lock(cell.key)
                if lock is None:
                    busy += 1
                    continue
                if store.done(cell.key):  # finished between the check and the lock
                    store.unlock(lock)
                    skipped += 1
                    continue
                inflight[backend.submit(cell, threads)] = (cell, lock)
            if not inflight:
                break
            for fut in backend.wait_any(list(inflight)):
                cell, lock = inflight.pop(fut)
                result = fut.result()
                store.write(result)
                store.unlock(lock)
                ran += 1
                errors += result.status != "ok"
                bar.update(cell, result)
                if on_result:
                    on_result(cell, result)
    bar.close()
    return CampaignSummary(len(cells), skipped, busy, ran, errors, time.perf_counter() - start)


class _Backend:
    """Where runs execute: ``submit`` returns a future, ``wait_any`` the finished ones."""

    capacity = 1

    def submit(self, cell: Cell, threads: int | None) -> Any:
        fut: cf.Future[RunResult] = cf.Future()
        fut.set_result(execute(cell.key, cell.config, threads))
        return fut

    def wait_any(self, futures: list[Any]) -> list[Any]:
        return list(cf.wait(futures, return_when=cf.FIRST_COMPLETED).done)


class _Processes(_Backend):
    def __init__(self, pool: cf.ProcessPoolExecutor, jobs: int) -> None:
        self.pool = pool
        self.capacity = jobs

    def submit(self, cell: Cell, threads: int | None) -> Any:
        return self.pool.submit(execute, cell.key, cell.config, threads)


class _Dask(_Backend):
    def __init__(self, client: Any) -> None:
        self.client = client
        workers = len(client.scheduler_info().get("workers", {})) or 1
        self.capacity = 2 * workers

    def submit(self, cell: Cell, threads: int | None) -> Any:
        return self.client.submit(execute, cell.key, cell.config, threads, pure=False)

    def wait_any(self, futures: list[Any]) -> list[Any]:
        from distributed import wait

        return list(wait(futures, return_when="FIRST_COMPLETED").done)


@contextlib.contextmanager
def _backend(jobs: int, scheduler: Any) -> Iterator[_Backend]:
    if scheduler:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - dependency declared
            raise RuntimeError(
                "--scheduler needs Dask distributed: pip install distributed"
            ) from None
        if isinstance(scheduler, Client):
            yield _Dask(scheduler)
            return
        with Client(scheduler) as client:
            yield _Dask(client)
    elif jobs > 1:
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
            yield _Processes(pool, jobs)
    else:
        yield _Backend()
