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
import functools
import json
import multiprocessing as mp
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import problems

from .. import plugins
from ..store import ComponentConfig, RunConfig, RunResult, RunStore, format_label, jsonable
from .config import Component, Experiment, run_seed
from .runner import checkpoint_schedule, execute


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
    )


@dataclass(frozen=True)
class Cell:
    key: str
    config: RunConfig

    @property
    def label(self) -> str:
        c = self.config
        return f"{c.problem.label}/{c.algorithm.label}/seed {c.seed_index}"


def plan(exp: Experiment) -> list[Cell]:
    """Every (problem, algorithm, seed) cell of the experiment with its key."""
    configs = _distinct_labels([resolve_cell(exp, p, a, s) for p, a, s in exp.cells()])
    return [Cell(cfg.key(), cfg) for cfg in configs]


def _distinct_labels(configs: list[RunConfig]) -> list[RunConfig]:
    """Algorithm labels leave out ``pop_size`` (usually one for the whole experiment); two
    configurations that differ only there get it in their labels, so that tables and
    statistics never merge them."""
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
            label = _label(cfg.algorithm.name, dict(cfg.algorithm.resolved), defaults)
            if label == cfg.algorithm.label:  # pop_size is the default: say so
                label = format_label(
                    cfg.algorithm.name, {"pop_size": cfg.algorithm.resolved["pop_size"]}
                )
            cfg = dataclasses.replace(
                cfg, algorithm=dataclasses.replace(cfg.algorithm, label=label)
            )
        out.append(cfg)
    return out


class Progress:
    """A status line per finished run: done/total, errors, the best value of each objective
    found so far (the ideal point of all stored fronts), the last run, ETA. Redrawn in place
    on a terminal; one plain line each elsewhere (a notebook, a pipe, a log file)."""

    def __init__(self, total: int, enabled: bool, stream: Any = None) -> None:
        self.total = total
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.in_place = bool(isatty and isatty())
        self.done = 0
        self.errors = 0
        self.best: dict[str, np.ndarray] = {}
        self.start = time.perf_counter()

    def update(self, cell: Cell, result: RunResult) -> None:
        self.done += 1
        self.errors += result.status != "ok"
        problem = cell.config.problem.label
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
            f"[{self.done}/{self.total}] {self.errors} error(s) | best f of {problem} so far {best} "
            f"| last {cell.label}: {last} | elapsed {_fmt(elapsed)}, ETA {_fmt(eta)}"
        )
        if self.in_place:
            self.stream.write("\r" + line.ljust(120)[:200])
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.done and self.in_place:
            self.stream.write("\n")
            self.stream.flush()


def _fmt(seconds: float) -> str:
    m, s = divmod(int(seconds + 0.5), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Interrupted(BaseException):
    """SIGTERM arrived: like ``KeyboardInterrupt`` for SIGINT, it stops a campaign cleanly
    (``bench run`` exits 128 + ``signum``)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"signal {signum}")
        self.signum = signum


@contextlib.contextmanager
def stop_on_sigterm() -> Iterator[None]:
    """Within the block (main thread), SIGTERM raises :class:`Interrupted`."""
    import signal

    def handler(signum: int, _frame: Any) -> None:
        raise Interrupted(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@dataclass
class CampaignSummary:
    total: int
    skipped_done: int
    skipped_busy: int
    ran: int
    errors: int
    seconds: float


def _storage_failure(result: RunResult, exc: OSError) -> RunResult:
    """``result`` as a failed run whose error says which path could not be written and why
    (the store has already removed its half-written temporary folder)."""
    where = exc.filename2 or exc.filename or "the run folder"  # a rename names its target second
    reason = exc.strerror or str(exc)
    return dataclasses.replace(
        result,
        status="error",
        error=f"storing run {result.key} failed: {where}: {reason} (nothing of it was kept; the "
        "next `bench run` computes it again)",
    )


def _quarantine_damaged(store: RunStore, cells: list[Cell]) -> None:
    """A stored cell that fails its integrity checks counts as missing: it is moved to the
    store's quarantine (one warning line each) and computed again."""
    for cell in cells:
        if not store.done(cell.key):
            continue
        check = store.check(cell.key)
        if check.damaged:
            where = store.quarantine(cell.key)
            print(
                f"warning: stored run {check.line()}; moved to {where} and computing it again",
                file=sys.stderr,
                flush=True,
            )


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
    cells = plan(exp)
    if scheduler:
        files_to_ship(cells)  # refuse what cannot reach the workers before anything is written
    _quarantine_damaged(store, cells)
    pending = [c for c in cells if not store.done(c.key)]

    def open_store() -> None:  # once the workers are known to be able to run the cells
        store.ensure_writable()
        record = jsonable(dataclasses.asdict(exp)) | {"cells": [c.key for c in cells]}
        store.write_experiment(record)

    start = time.perf_counter()
    bar = Progress(len(pending), progress)
    tally = collections.Counter(skipped=len(cells) - len(pending))

    def claim(cell: Cell) -> Callable[[], None] | None:
        if store.done(cell.key):  # finished by another process meanwhile
            tally["skipped"] += 1
            return None
        lock = store.try_lock(cell.key)
        if lock is None:
            tally["busy"] += 1
            return None
        if store.done(cell.key):  # finished between the check and the lock
            store.unlock(lock)
            tally["skipped"] += 1
            return None
        return functools.partial(store.unlock, lock)

    def done(cell: Cell, result: RunResult) -> None:
        try:
            store.write(result)
        except OSError as exc:  # a full disk, an unwritable file: the run failed, the rest go on
            result = _storage_failure(result, exc)
            try:
                store.write(result)
            except OSError:
                pass  # not even the error record fits: the message below is all there is
            print(f"error: {result.error}", file=sys.stderr, flush=True)
        tally["ran"] += 1
        tally["errors"] += result.status != "ok"
        bar.update(cell, result)
        if on_result:
            on_result(cell, result)

    try:
        execute_cells(
            pending, jobs=jobs, scheduler=scheduler, before=open_store, claim=claim, on_result=done
        )
    except (KeyboardInterrupt, Interrupted) as exc:
        bar.close()
        remaining = sum(1 for c in cells if not store.done(c.key))
        name = "SIGTERM" if isinstance(exc, Interrupted) else "SIGINT"
        print(
            f"interrupted by {name}: {tally['ran']} run(s) stored in this session, "
            f"{len(cells) - remaining} of {len(cells)} done, {remaining} remaining (the runs "
            "in flight were abandoned: nothing half-written, their locks released); run the "
            "same command again to complete the experiment",
            file=sys.stderr,
            flush=True,
        )
        raise
    bar.close()
    return CampaignSummary(
        len(cells),
        tally["skipped"],
        tally["busy"],
        tally["ran"],
        tally["errors"],
        time.perf_counter() - start,
    )


def execute_cells(
    cells: Iterable[Cell],
    *,
    jobs: int = 1,
    scheduler: Any = None,
    before: Callable[[], None] | None = None,
    claim: Callable[[Cell], Callable[[], None] | None] | None = None,
    on_result: Callable[[Cell, RunResult], None],
) -> None:
    """Run ``cells`` in this process, in ``jobs`` local processes or on a Dask scheduler,
    keeping as many in flight as the backend has workers (robot evaluations then use one
    thread each). ``before()`` runs once the backend is up and (on Dask) the workers are
    checked, before the first cell. ``claim(cell)``, called just before a cell starts, returns a function that
    releases it once its result is handled, or ``None`` to skip the cell; ``on_result``
    receives every result as it arrives."""
    pending = collections.deque(cells)
    threads = 1 if (jobs > 1 or scheduler) else None
    with _backend(jobs, scheduler) as backend:
        if isinstance(backend, _Dask):
            backend.prepare(list(pending))
        if before is not None:
            before()
        inflight: dict[Any, tuple[Cell, Callable[[], None]]] = {}
        attempts: collections.Counter[str] = collections.Counter()
        try:
            while pending or inflight:
                while pending and len(inflight) < backend.capacity:
                    cell = pending.popleft()
                    release = claim(cell) if claim else _nothing
                    if release is not None:
                        try:
                            fut = backend.submit(cell, threads)
                        except BaseException:  # interrupted inside an in-process run
                            release()
                            raise
                        inflight[fut] = (cell, release)
                if not inflight:
                    break
                for fut in backend.wait_any(list(inflight)):
                    cell, release = inflight.pop(fut)
                    try:
                        result = fut.result()
                    except Exception as exc:  # the worker died (or the pool broke) under it
                        attempts[cell.key] += 1
                        if backend.retry_after(exc) and attempts[cell.key] <= WORKER_RETRIES:
                            inflight[backend.submit(cell, threads)] = (cell, release)
                            continue
                        result = _worker_failure(cell, exc, attempts[cell.key])
                    try:
                        on_result(cell, result)
                    finally:
                        release()
        except BaseException:
            # stop: abandon the runs in flight (nothing of theirs is stored yet) and free them
            backend.abandon(list(inflight))
            for _, release in inflight.values():
                release()
            raise


def _nothing() -> None:
    return None


#: how often a cell whose local worker process died is tried again before it is recorded as
#: failed (Dask retries by itself, ``distributed.scheduler.allowed-failures``)
WORKER_RETRIES = 2


def _worker_failure(cell: Cell, exc: BaseException, attempts: int) -> RunResult:
    """A failed run for a cell whose worker died ``attempts`` times (a crash of the process,
    not an exception of the run: those come back as results)."""
    return RunResult(
        key=cell.key,
        config=cell.config,
        status="error",
        error=f"the worker process running it died {attempts} time(s); last: "
        f"{type(exc).__name__}: {exc}",
        started=time.time(),
        finished=time.time(),
    )


class _Backend:
    """Where runs execute: ``submit`` returns a future, ``wait_any`` the finished ones."""

    capacity = 1

    def submit(self, cell: Cell, threads: int | None) -> Any:
        fut: cf.Future[RunResult] = cf.Future()
        fut.set_result(execute(cell.key, cell.config, threads))
        return fut

    def wait_any(self, futures: list[Any]) -> list[Any]:
        return list(cf.wait(futures, return_when=cf.FIRST_COMPLETED).done)

    def abandon(self, futures: list[Any]) -> None:
        """Give up the runs of ``futures`` at once (the campaign is being stopped)."""
        for fut in futures:
            fut.cancel()

    def retry_after(self, exc: BaseException) -> bool:
        """Whether a cell whose future raised ``exc`` should be submitted again (after making
        the backend usable again)."""
        return False


class _Processes(_Backend):
    def __init__(self, jobs: int) -> None:
        self.capacity = jobs
        self.abandoned = False
        self.pool = self._new_pool()

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(max_workers=self.capacity, mp_context=mp.get_context("spawn"))

    def retry_after(self, exc: BaseException) -> bool:
        if not isinstance(exc, cf.process.BrokenProcessPool):
            return False
        self._renew_if_broken()
        return True

    def _renew_if_broken(self) -> None:
        if getattr(self.pool, "_broken", False):  # one new pool for all the cells it took down
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = self._new_pool()

    def close(self) -> None:
        # after an abandon the workers are gone: waiting for the pool could wait forever
        self.pool.shutdown(wait=not self.abandoned, cancel_futures=True)

    def abandon(self, futures: list[Any]) -> None:
        # the pool would wait for its running tasks at shutdown: end the workers instead
        # (they never write to the store; the parent stores what they return)
        workers = list(getattr(self.pool, "_processes", {}).values())
        self.abandoned = True
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in workers:
            process.terminate()
        for process in workers:
            process.join(timeout=10)

    def submit(self, cell: Cell, threads: int | None) -> Any:
        self._renew_if_broken()  # a worker died since the last submission
        try:
            return self.pool.submit(execute, cell.key, cell.config, threads)
        except cf.process.BrokenProcessPool:  # it died just now
            self._renew_if_broken()
            return self.pool.submit(execute, cell.key, cell.config, threads)


class _Dask(_Backend):
    def __init__(self, client: Any) -> None:
        self.client = client
        workers = len(client.scheduler_info().get("workers", {})) or 1
        self.capacity = 2 * workers

    def submit(self, cell: Cell, threads: int | None) -> Any:
        return self.client.submit(execute, cell.key, cell.config, threads, pure=False)

    def prepare(self, cells: list[Cell]) -> None:
        """Before the first run: every worker must have the planned version of each plug-in
        distribution, and receives the single-file ``module:callable`` plug-ins."""
        check_worker_versions(self.client, cells)
        for path in files_to_ship(cells):
            self.client.upload_file(str(path))

    def wait_any(self, futures: list[Any]) -> list[Any]:
        from distributed import wait

        return list(wait(futures, return_when="FIRST_COMPLETED").done)


def check_worker_versions(client: Any, cells: list[Cell]) -> None:
    """Refuse a campaign whose plug-in distributions are missing, or at another version, on
    some Dask worker (its runs would fail or, worse, run other code than was planned)."""
    wanted = sorted(
        {
            (str(plugin["distribution"]), plugin.get("version"))
            for cell in cells
            for plugin in (cell.config.problem.plugin, cell.config.algorithm.plugin)
            if plugin and plugin.get("distribution")
        }
    )
    for dist, version in wanted:
        found = client.run(installed_version, dist)
        wrong = {w: v for w, v in found.items() if v != version}
        if wrong:
            seen = ", ".join(f"{w}: {v or 'not installed'}" for w, v in sorted(wrong.items()))
            raise plugins.PluginError(
                f"plug-in distribution {dist} {version} is not what every Dask worker has ({seen}); "
                "install that version on the workers or run without --scheduler"
            )


def installed_version(distribution: str) -> str | None:
    """The version of ``distribution`` installed in this process's environment, or None."""
    from importlib import metadata

    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def files_to_ship(cells: list[Cell]) -> list[Path]:
    """The source files of the ``module:callable`` plug-ins that belong to no distribution
    (Dask workers must receive them); a module inside a package folder, which a file upload
    cannot carry, raises :class:`~benchmark.plugins.PluginError`."""
    files: list[Path] = []
    for cell in cells:
        for kind, part in (
            ("problems", cell.config.problem),
            ("algorithms", cell.config.algorithm),
        ):
            plugin = part.plugin
            if plugin is None or plugin.get("distribution") or "entry_point" in plugin:
                continue
            module = part.name.partition(":")[0]
            path = plugins.module_file(kind, part.name)
            if path is None or "." in module or path.name == "__init__.py":
                raise plugins.PluginError(
                    f"{kind[:-1]} {part.name!r} is a module of a package folder, which cannot "
                    "be sent to Dask workers; install it as a package (pip install -e DIR) on "
                    "every worker, or run without --scheduler"
                )
            if path not in files:
                files.append(path)
    return files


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
        processes = _Processes(jobs)
        try:
            yield processes
        finally:
            processes.close()
    else:
        yield _Backend()
