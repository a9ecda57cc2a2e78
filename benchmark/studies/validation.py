"""``bench validate``: every registered optimiser on test problems with known fronts.

Protocol (that of ``shared/reference/algorithms.md``): ``budget`` evaluations, ``pop_size``
individuals (and archive), seeds 1..``seeds``, hypervolume (moocore, exact) of the reported
front in the objectives' own scale against the reference point (1.1, …, 1.1), points that do
not dominate it counted as nothing. Reported per algorithm and problem: median and IQR.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from pymoo.optimize import minimize

import algorithms
import problems

from ..analysis.indicators import hypervolume

DEFAULT_PROBLEMS = ("zdt1", "zdt2", "zdt4", "zdt6", "dtlz1", "dtlz2", "dtlz3", "dtlz4")
#: entries with this tag are too large for the protocol's 25,000 evaluations
SKIP_TAG = "paper-scale"


def default_algorithms() -> list[str]:
    """Every registered algorithm (plug-ins included) not tagged ``paper-scale``."""
    from .. import plugins

    return [n for n, e in plugins.entries("algorithms").items() if SKIP_TAG not in e.tags]


def front_hypervolume(f: np.ndarray | None, n_obj: int, ref: float = 1.1) -> float:
    """HV of ``f`` (n, m) against (ref, …, ref); points not dominating it are ignored."""
    if f is None or len(f) == 0:
        return 0.0
    return hypervolume(np.atleast_2d(f), np.full(n_obj, ref))


@dataclass(frozen=True)
class Cell:
    algorithm: str
    problem: str
    seed: int
    budget: int
    pop_size: int


def run_cell(cell: Cell) -> tuple[Cell, float, float]:
    """(cell, hypervolume, seconds); a run that raises gets NaN (and a message on stderr)."""
    import sys
    import traceback

    from .. import plugins

    start = time.perf_counter()
    try:
        plugins.resolve("problems", cell.problem)  # a plug-in must be loaded in the worker too
        plugins.resolve("algorithms", cell.algorithm)
        problem = problems.get_problem(cell.problem)
        algorithm = algorithms.create(cell.algorithm, pop_size=cell.pop_size)
        res = minimize(problem, algorithm, ("n_eval", cell.budget), seed=cell.seed)
        hv = front_hypervolume(res.F, problem.n_obj)
    except Exception:
        print(f"{cell}: failed\n{traceback.format_exc()}", file=sys.stderr)
        hv = float("nan")
    return cell, hv, time.perf_counter() - start


def validate(
    algorithm_names: Sequence[str],
    problem_names: Sequence[str] = DEFAULT_PROBLEMS,
    seeds: int = 10,
    budget: int = 25_000,
    pop_size: int = 100,
    jobs: int = 1,
    progress: Callable[[str], None] | None = None,
) -> dict[tuple[str, str], list[float]]:
    """Hypervolumes per (algorithm, problem), one per seed (1..seeds), in seed order."""
    cells = [
        Cell(a, p, s, budget, pop_size)
        for a in algorithm_names
        for p in problem_names
        for s in range(1, seeds + 1)
    ]
    results: dict[tuple[str, str], dict[int, float]] = {}
    done = 0
    with mp.get_context("spawn").Pool(jobs) if jobs > 1 else _Serial() as pool:
        for cell, hv, secs in pool.imap_unordered(run_cell, cells):
            results.setdefault((cell.algorithm, cell.problem), {})[cell.seed] = hv
            done += 1
            if progress:
                progress(
                    f"[{done}/{len(cells)}] {cell.algorithm} {cell.problem} seed {cell.seed}: HV {hv:.6f} ({secs:.1f} s)"
                )
    return {k: [v[s] for s in sorted(v)] for k, v in results.items()}


class _Serial:
    def __enter__(self) -> _Serial:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def imap_unordered(self, fn, items):
        return map(fn, items)


def markdown_table(
    results: dict[tuple[str, str], list[float]], problem_names: Sequence[str]
) -> str:
    """Rows = algorithms, columns = problems, cells = 'median (IQR)'."""
    algs = sorted({a for a, _ in results})
    head = "| algorithm | " + " | ".join(problem_names) + " |"
    sep = "|---|" + "---|" * len(problem_names)
    rows = [head, sep]
    for a in algs:
        cells = []
        for p in problem_names:
            hv = results.get((a, p))
            if not hv:
                cells.append("–")
                continue
            ok = [v for v in hv if not np.isnan(v)]
            if not ok:
                cells.append("failed")
                continue
            q1, med, q3 = np.percentile(ok, [25, 50, 75])
            note = f", {len(hv) - len(ok)} failed" if len(ok) < len(hv) else ""
            cells.append(f"{med:.4f} ({q3 - q1:.1e}{note})")
        rows.append(f"| {a} | " + " | ".join(cells) + " |")
    return "\n".join(rows)
