"""The status line of a running campaign (``bench run`` without ``--quiet``)."""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

from ..store import RunResult
from .cells import Cell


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
