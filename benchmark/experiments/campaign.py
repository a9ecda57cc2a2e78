"""Running an experiment: resolve its cells, skip the stored ones, run the rest in this process,
in local worker processes or on a Dask cluster, store each result as it arrives.

The parts live next door: the cells and their labels in :mod:`~benchmark.experiments.cells`,
the status line in :mod:`~benchmark.experiments.progress`, where runs execute in
:mod:`~benchmark.experiments.backends`. This module is the loop that ties them to the store.

Seeds: seed index i of an experiment gets the pymoo seed ``SeedSequence(master, spawn_key=(i,))``
(:func:`~benchmark.experiments.config.run_seed`); pymoo draws every algorithm's initial
population first from that seed, so with equal population sizes all algorithms start from the
same points (common random numbers); a smaller population (MOEA/D's Das–Dennis count) gets the
first rows of the same draw.
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import functools
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from ..store import RunResult, RunStore, jsonable
from .backends import Backend, RunFuture, check_cells, open_backend
from .cells import Cell, plan
from .config import Experiment
from .progress import Progress

#: how often a cell whose own worker process died is run again before it is recorded as
#: failed, unless the backend says otherwise (Dask has retried it itself,
#: ``distributed.scheduler.allowed-failures``)
WORKER_RETRIES = 2

#: releases a claimed cell (its lock in the store) once its result is handled
Release = Callable[[], None]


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
class BuildLog:
    """What the runs of a campaign compiled: the problem ``instances`` (distinct problem
    labels) whose runs used a compiled evaluator, their distinct evaluator ``signatures``,
    and the evaluator libraries ``compiled`` and ``loaded`` from the cache, summed over the
    runs (each run reports its own, from whichever process ran it). ``counted`` says whether
    any run reported build counts (an evaluator that does not count them reports none)."""

    instances: set[str] = dataclasses.field(default_factory=set)
    signatures: set[str] = dataclasses.field(default_factory=set)
    compiled: int = 0
    loaded: int = 0
    counted: bool = False

    def add(self, cell: Cell, result: RunResult) -> None:
        """Count the run of ``cell`` (its ``details``: evaluator backend and signature, and
        the ``builds`` it made)."""
        details = result.details or {}
        signature = details.get("evaluator_signature")
        if signature is not None or details.get("evaluator_backend") is not None:
            self.instances.add(cell.config.problem.label)
        if signature is not None:
            self.signatures.add(str(signature))
        builds = details.get("builds")
        if builds is not None:
            self.counted = True
            self.compiled += int(builds.get("compiled", 0))
            self.loaded += int(builds.get("loaded", 0))

    def line(self) -> str | None:
        """The log line; ``None`` when no run used a compiled evaluator."""
        if not self.instances and not (self.compiled or self.loaded):
            return None
        kinds = f"{len(self.signatures)}" if self.signatures else "unknown"
        builds = (
            f"{self.compiled} compiled, {self.loaded} loaded from the cache"
            if self.counted
            else "compiled and loaded not counted by this evaluator"
        )
        return (
            f"evaluators: {len(self.instances)} problem instance(s), {kinds} evaluator "
            f"signature(s); libraries: {builds}"
        )


@dataclass
class CampaignSummary:
    """What one :func:`run_campaign` did: ``total`` cells planned, ``skipped_done`` already
    stored, ``skipped_busy`` claimed by another process, ``ran`` (of which ``errors``
    failed) in ``seconds`` of wall time. ``builds`` is the compile log of the runs that ran
    (:class:`BuildLog`)."""

    total: int
    skipped_done: int
    skipped_busy: int
    ran: int
    errors: int
    seconds: float
    builds: BuildLog = dataclasses.field(default_factory=BuildLog)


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
    cells = plan(exp)
    check_cells(cells, scheduler=scheduler)  # before anything is written
    campaign = _Campaign(exp, cells, progress, on_result)
    try:
        execute_cells(
            campaign.pending,
            jobs=jobs,
            scheduler=scheduler,
            before=campaign.open_store,
            claim=campaign.claim,
            on_result=campaign.store_result,
        )
    except (KeyboardInterrupt, Interrupted) as exc:
        campaign.progress.close()
        print(campaign.interruption(exc), file=sys.stderr, flush=True)
        raise
    campaign.progress.close()
    return campaign.summary()


class _Campaign:
    """The store's side of one :func:`run_campaign`: which cells are left, claiming each just
    before it runs, storing each result, and the tally of what happened."""

    def __init__(
        self,
        exp: Experiment,
        cells: list[Cell],
        progress: bool,
        on_result: Callable[[Cell, RunResult], None] | None,
    ) -> None:
        self.exp = exp
        self.cells = cells
        self.store = RunStore(exp.directory)
        _quarantine_damaged(self.store, cells)
        self.pending = [c for c in cells if not self.store.done(c.key)]
        self.on_result = on_result
        self.start = time.perf_counter()
        self.progress = Progress(len(self.pending), progress)
        self.skipped = len(cells) - len(self.pending)
        self.busy = self.ran = self.errors = 0
        self.builds = BuildLog()

    def open_store(self) -> None:
        """Make the store and record the experiment, once the backend is known to be able
        to run the cells (a refused Dask cluster writes nothing)."""
        self.store.ensure_writable()
        record = jsonable(dataclasses.asdict(self.exp)) | {
            "cells": [c.key for c in self.cells],
            "instances": instances(self.exp, self.cells),
        }
        self.store.write_experiment(record)

    def claim(self, cell: Cell) -> Release | None:
        """Lock ``cell`` for this process; ``None`` (skip it) if it is stored or locked by
        another process meanwhile."""
        if self.store.done(cell.key):  # finished by another process meanwhile
            self.skipped += 1
            return None
        lock = self.store.try_lock(cell.key)
        if lock is None:
            self.busy += 1
            return None
        if self.store.done(cell.key):  # finished between the check and the lock
            self.store.unlock(lock)
            self.skipped += 1
            return None
        return functools.partial(self.store.unlock, lock)

    def store_result(self, cell: Cell, result: RunResult) -> None:
        """Store ``result``; a storage failure makes it a failed run and the campaign goes on."""
        try:
            self.store.write(result)
        except OSError as exc:  # a full disk, an unwritable file: the run failed, the rest go on
            result = _storage_failure(result, exc)
            try:
                self.store.write(result)
            except OSError:
                pass  # not even the error record fits: the message below is all there is
            print(f"error: {result.error}", file=sys.stderr, flush=True)
        self.ran += 1
        self.errors += result.status != "ok"
        self.builds.add(cell, result)
        self.progress.update(cell, result)
        if self.on_result:
            self.on_result(cell, result)

    def interruption(self, exc: BaseException) -> str:
        """The line that tells what a signal left behind and how to go on."""
        total = len(self.cells)
        remaining = sum(1 for c in self.cells if not self.store.done(c.key))
        name = "SIGTERM" if isinstance(exc, Interrupted) else "SIGINT"
        return (
            f"interrupted by {name}: {self.ran} run(s) stored in this session, "
            f"{total - remaining} of {total} done, {remaining} remaining (the runs "
            "in flight were abandoned: nothing half-written, their locks released); run the "
            "same command again to complete the experiment"
        )

    def summary(self) -> CampaignSummary:
        return CampaignSummary(
            total=len(self.cells),
            skipped_done=self.skipped,
            skipped_busy=self.busy,
            ran=self.ran,
            errors=self.errors,
            seconds=time.perf_counter() - self.start,
            builds=self.builds,
        )


def instances(exp: Experiment, cells: list[Cell]) -> list[dict[str, Any]]:
    """The problems of ``exp`` as they appear in tables, in order: registry ``name``,
    ``label``, the ``suite`` each came from (``""`` when listed itself), the suite's own
    ``member`` label for it, and for a plug-in suite its ``suite_plugin`` provenance.
    ``cells`` are :func:`~.cells.plan`'s, in the order of ``exp.cells()``."""
    import problems

    from .. import plugins
    from .component import Component

    suite_of = dict(exp.problem_origins)
    member_of: dict[Component, str] = {}
    for suite in dict.fromkeys(s for s in suite_of.values() if s):
        for m in problems.suite_members(suite):
            member_of.setdefault(Component.of(m.problem, m.options), m.label)
    out: dict[str, dict[str, Any]] = {}
    for cell, (problem, _algorithm, _seed) in zip(cells, exp.cells(), strict=True):
        label = cell.config.problem.label
        if label in out:
            continue
        suite = suite_of[problem]
        item: dict[str, Any] = {"name": problem.name, "label": label, "suite": suite}
        if suite:
            item["member"] = member_of.get(problem, label)
            provenance = plugins.provenance("suites", suite)
            if provenance is not None:
                item["suite_plugin"] = provenance
        out[label] = item
    return list(out.values())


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


def execute_cells(
    cells: Iterable[Cell],
    *,
    jobs: int = 1,
    scheduler: Any = None,
    before: Callable[[], None] | None = None,
    claim: Callable[[Cell], Release | None] | None = None,
    on_result: Callable[[Cell, RunResult], None],
) -> None:
    """Run ``cells`` in this process, in ``jobs`` local processes or on a Dask scheduler,
    keeping as many in flight as the backend has workers (robot evaluations then use one
    thread each). ``before()`` runs once the backend is up and (on Dask) the workers are
    checked, before the first cell. ``claim(cell)``, called just before a cell starts, returns
    a function that releases it once its result is handled, or ``None`` to skip the cell;
    ``on_result`` receives every result as it arrives.

    A cell whose worker process died is run again; only the deaths of its *own* process count
    against it, and after :attr:`Backend.own_retries` of them more it is recorded as a failed
    run. Where each worker holds one cell (the local backend, ``isolated``), every death is
    the cell's own and it is simply submitted again. Where a dying worker takes several cells
    down with it (Dask), none can be told from the culprit, so each is run again *alone*
    (nothing else in flight): a good cell is never given up on for another cell's crash. On
    any exception (a signal among them) the runs in flight are abandoned and released before
    it propagates.
    """
    pending = collections.deque(cells)
    with contextlib.closing(open_backend(list(pending), jobs=jobs, scheduler=scheduler)) as backend:
        if before is not None:
            before()
        _Loop(backend, claim or _claim_all, on_result).run(pending)


def _claim_all(_cell: Cell) -> Release:
    return _nothing


def _nothing() -> None:
    return None


@dataclass
class _Flight:
    """A submitted cell: its release, and whether it runs with nothing else in flight."""

    cell: Cell
    release: Release
    alone: bool


class _Loop:
    """The scheduling loop of :func:`execute_cells` over one backend."""

    def __init__(
        self,
        backend: Backend,
        claim: Callable[[Cell], Release | None],
        on_result: Callable[[Cell, RunResult], None],
    ) -> None:
        self.backend = backend
        self.claim = claim
        self.on_result = on_result
        self.isolated = bool(getattr(backend, "isolated", False))
        self.own_retries = int(getattr(backend, "own_retries", WORKER_RETRIES))
        self.inflight: dict[RunFuture, _Flight] = {}
        #: deaths of each cell's own worker process
        self.deaths: collections.Counter[str] = collections.Counter()
        #: claimed cells to run again: as usual (``retry``), or alone (``suspects``)
        self.retry: collections.deque[tuple[Cell, Release]] = collections.deque()
        self.suspects: collections.deque[tuple[Cell, Release]] = collections.deque()

    def run(self, pending: collections.deque[Cell]) -> None:
        try:
            while pending or self.inflight or self.retry or self.suspects:
                self._fill(pending)
                if not self.inflight:
                    break
                for fut in self.backend.wait_any(list(self.inflight)):
                    self._finish(fut)
        except BaseException:
            # stop: abandon the runs in flight (nothing of theirs is stored yet) and free them
            self.backend.abandon(list(self.inflight))
            held = [(f.cell, f.release) for f in self.inflight.values()]
            for _, release in [*held, *self.retry, *self.suspects]:
                release()
            raise

    def _fill(self, pending: collections.deque[Cell]) -> None:
        """Submit cells until the backend is full or none are left: cells to retry first;
        while suspects wait or one runs, only that one runs, alone."""
        if self.suspects or any(f.alone for f in self.inflight.values()):
            if not self.inflight and self.suspects:
                self._submit(*self.suspects.popleft(), alone=True)
            return
        while self.retry and len(self.inflight) < self.backend.capacity:
            self._submit(*self.retry.popleft(), alone=False)
        while pending and len(self.inflight) < self.backend.capacity:
            cell = pending.popleft()
            claimed = self.claim(cell)
            if claimed is not None:
                self._submit(cell, claimed, alone=False)

    def _submit(self, cell: Cell, release: Release, *, alone: bool) -> None:
        try:
            fut = self.backend.submit(cell)
        except BaseException:  # interrupted inside an in-process run
            release()
            raise
        self.inflight[fut] = _Flight(cell, release, alone)

    def _finish(self, fut: RunFuture) -> None:
        """Hand on the result of ``fut``, or run its cell again if its worker died."""
        flight = self.inflight.pop(fut)
        cell, release = flight.cell, flight.release
        try:
            result = fut.result()
        except Exception as exc:  # the worker died (or the cluster gave up on it) under it
            if not self.backend.retry_after(exc):
                result = _worker_failure(cell, exc, None)
            elif not (self.isolated or flight.alone):
                self.suspects.append((cell, release))  # maybe another cell's death: alone
                return
            else:
                self.deaths[cell.key] += 1  # its own process died
                if self.deaths[cell.key] <= self.own_retries:
                    self.retry.append((cell, release))
                    return
                result = _worker_failure(cell, exc, self.deaths[cell.key])
        try:
            self.on_result(cell, result)
        finally:
            release()


def _worker_failure(cell: Cell, exc: BaseException, deaths: int | None) -> RunResult:
    """A failed run for a cell whose own worker died ``deaths`` times (a crash of the
    process, not an exception of the run: those come back as results), or that the backend
    could not run at all (``deaths=None``)."""
    what = (
        f"the worker process running it died {deaths} time(s); last"
        if deaths is not None
        else "the backend could not run it"
    )
    return RunResult(
        key=cell.key,
        config=cell.config,
        status="error",
        error=f"{what}: {type(exc).__name__}: {exc}",
        started=time.time(),
        finished=time.time(),
    )
