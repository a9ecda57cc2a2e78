"""The Python API's entry points; the ``bench`` command calls the same functions.

A suite runs by name: ``Experiment(suites=["zdt"], algorithms=["nsga2"])`` expands every
member into a problem (in member order, after the problems listed themselves);
:func:`suites` lists what can be named there.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import problems
from algorithms.core.options import check_int

from . import plugins
from .experiments.campaign import run_campaign
from .experiments.config import Experiment
from .paths import results_dir
from .results import Results


def run_experiment(
    experiment: Experiment,
    *,
    jobs: int = 1,
    scheduler: Any = None,
    progress: bool = False,
) -> Results:
    """Run every cell of ``experiment`` that is not stored yet and return its results.

    ``jobs`` local worker processes, or ``scheduler`` (a Dask scheduler address or a
    ``distributed.Client``); ``progress`` prints one status line per finished run to stderr
    (redrawn in place on a terminal, one line each in a notebook or a pipe). Runs that raise
    are recorded with their tracebacks (``Results.errors()``) and the campaign goes on.
    Raises ``ValueError`` for ``jobs < 1`` and :class:`~benchmark.store.StoreError` for an
    output folder that cannot be written.
    """
    check_int("jobs", jobs)
    summary = run_campaign(experiment, jobs=jobs, scheduler=scheduler, progress=progress)
    return Results(experiment.directory, campaign=summary)


def open_results(
    out: Path | str | None = None,
    name: str = "default",
    *,
    skip_damaged: bool = False,
    reference: str = "auto",
    references: Sequence[Path | str] = (),
) -> Results:
    """The results stored under ``out/name`` (``out`` defaults to the project's
    ``results/`` or ``$TRAJBENCH_RESULTS``): the runs of the experiment's last configuration.
    Raises ``ValueError`` when nothing is stored there and :class:`~benchmark.store.StoreError`
    naming each damaged run unless ``skip_damaged`` (then they are left out:
    ``Results.damaged`` lists them). ``reference`` and ``references``: the normalisation, as
    :class:`Results` takes them (docs/references.md)."""
    folder = (Path(out) if out is not None else results_dir()) / name
    results = Results(folder, skip_damaged=skip_damaged, reference=reference, references=references)
    return results.require_runs()


def suites() -> dict[str, tuple[problems.SuiteMember, ...]]:
    """Every registered suite (built-ins, then plug-ins from the ``trajbench.suites`` entry
    points, sorted) with its members in order, as ``bench list`` shows them. Raises
    ``ValueError`` when a suite's members cannot be read (a lazy suite whose callable fails)."""
    return {name: problems.suite_members(name) for name in plugins.entries("suites")}
