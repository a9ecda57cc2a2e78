"""The grid-convergence study that justifies the robot problems' default number of steps
(docs/spec.md §4): for each grid N, random decision vectors evaluated on N steps and on a grid
``refine`` times finer.

    python -m studies convergence [--problem paper] [--grids 100,200,400,800]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import problems
from problems.measure.calibration import uniform_sample
from problems.planning.problem import TrajectoryProblem


@dataclass
class ConvergenceRow:
    """How a grid of ``n_steps`` compares with one ``refine`` times finer, over ``n`` ξ."""

    n_steps: int
    n: int
    t_final: float
    within_f1: float
    within_f2: float
    within_f3: float
    within_all: float
    within_all_regular: float
    n_regular: int
    verdict_flips: int
    median_rel_err: tuple[float, float, float]

    def line(self) -> str:
        m = self.median_rel_err
        return (
            f"  N = {self.n_steps:5d} (dt = {self.t_final / self.n_steps:.4g} s): f1 within 1% {self.within_f1:6.1%}, "
            f"f2 within 2% {self.within_f2:6.1%}, f3 within 1% {self.within_f3:6.1%}, all three "
            f"{self.within_all:6.1%} (among the {self.n_regular} ξ within the joint limits: "
            f"{self.within_all_regular:6.1%}); feasibility flips {self.verdict_flips}; median rel. err "
            f"{m[0]:.1e} / {m[1]:.1e} / {m[2]:.1e}"
        )


def convergence(
    variant: str = "paper",
    grids: tuple[int, ...] = (100, 200, 400, 800),
    refine: int = 10,
    n: int = 300,
    seed: int = 0,
) -> list[ConvergenceRow]:
    """The docs/spec.md §4 study: for each grid N, the share of ξ whose f1, f3 are within 1 % and f2
    within 2 % of the grid ``refine``·N, and how many feasibility verdicts change."""
    base = problems.get_problem(variant, n_steps=grids[0])
    assert isinstance(base, TrajectoryProblem)
    x = uniform_sample(base, n, seed)
    rows = []
    for steps in grids:
        coarse = problems.get_problem(variant, n_steps=steps)
        fine = problems.get_problem(variant, n_steps=refine * steps)
        fc, gc = coarse.evaluate(x, return_values_of=["F", "G"])
        ff, gf = fine.evaluate(x, return_values_of=["F", "G"])
        rel = np.abs(fc - ff) / np.maximum(np.abs(ff), 1e-300)
        ok1, ok2, ok3 = rel[:, 0] <= 0.01, rel[:, 1] <= 0.02, rel[:, 2] <= 0.01
        regular = gf[:, 1] <= 0  # diverged IK paths leave the joint limits and never converge
        flips = int(((gc <= 0).all(axis=1) != (gf <= 0).all(axis=1)).sum())
        rows.append(
            ConvergenceRow(
                n_steps=steps,
                n=n,
                t_final=coarse.settings.t_final,
                within_f1=float(ok1.mean()),
                within_f2=float(ok2.mean()),
                within_f3=float(ok3.mean()),
                within_all=float((ok1 & ok2 & ok3).mean()),
                within_all_regular=float((ok1 & ok2 & ok3)[regular].mean()),
                n_regular=int(regular.sum()),
                verdict_flips=flips,
                median_rel_err=tuple(float(v) for v in np.median(rel, axis=0)),  # type: ignore[arg-type]
            )
        )
    return rows
