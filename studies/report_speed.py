"""How long the suite-level report takes: ``python -m studies report-speed`` (issue target: every
suite-level table and figure of 1,500 stored runs in at most 20 s on the project's 2-core
machine).

It times, in one process and in the order ``bench report --suite-tables`` and ``bench plot``
run them, each stage of building the suite-level outputs of one stored experiment from cold
(nothing of the experiment read before):

* ``open`` — :class:`~benchmark.results.Results`: the record of every run and the size and
  SHA-256 of every data file (tables are parsed later, when first needed);
* ``runtimes`` — the hypervolume-gap trace of every run from its archive log (or its
  checkpoints, for older runs) and the first evaluation reaching each target;
* ``tables`` — ``report/suite/``: area under the ECDF with bootstrap intervals, ERT,
  fixed-budget, feasibility and ranking tables (CSV, Markdown, LaTeX);
* ``figures`` — the ECDFs (evaluations, seconds, per group), the feasibility curves and the
  critical-difference diagram, as PNG and PDF under ``plots/``.

The outputs are the experiment's ordinary ``report/suite`` and ``plots`` files (regenerated
output, as the two commands write them).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from benchmark import reporting


@dataclass
class ReportSpeed:
    """Seconds per stage (``stages``: name → seconds, in order), the number of runs and of
    files written."""

    directory: Path
    runs: int = 0
    stages: dict[str, float] = field(default_factory=dict)
    files: int = 0

    @property
    def total(self) -> float:
        return sum(self.stages.values())

    def lines(self) -> list[str]:
        per_run = 1e3 * self.total / max(self.runs, 1)
        out = [f"{self.directory}: {self.runs} runs, {self.files} files written"]
        out += [f"  {name:<9s} {seconds:7.2f} s" for name, seconds in self.stages.items()]
        out.append(f"  {'total':<9s} {self.total:7.2f} s  ({per_run:.1f} ms per run)")
        return out


def measure(directory: Path | str) -> ReportSpeed:
    """Build every suite-level table and figure of the experiment in ``directory`` from cold,
    timing each stage (see the module docstring)."""
    from benchmark.results import Results

    report = ReportSpeed(Path(directory))
    clock = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        report.stages[name] = now - clock
        clock = now

    results = Results(directory).require_runs()
    report.runs = len(results.keys)
    lap("open")
    results.runtimes()
    lap("runtimes")
    written = reporting.write_suite_tables(results)
    lap("tables")
    written += reporting.save_suite_plots(results)
    lap("figures")
    report.files = len(written)
    return report
