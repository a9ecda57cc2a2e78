"""An example trajbench plug-in.

* ``pareto-es``: a (μ + μ) evolution strategy: every parent makes one child by Gaussian
  mutation with a step that shrinks over the run; survival by non-dominated rank and crowding
  (constrained domination). It evaluates exactly ``pop_size`` children per generation and
  never more than the evaluation budget.
* ``truss``: the two-bar truss design problem (Deb, Pratap & Moitra 2000): choose the bar
  cross-sections x1, x2 (m²) and the height y (m) that minimise the volume of the truss and
  the larger of the two bar stresses under a 100 kN load, with the stress at most
  ``max_stress`` (kPa).
* ``eps_plus``: the additive epsilon indicator of a front against the reference set
  (lower is better), by moocore.
"""

from __future__ import annotations

from typing import Any

import moocore
import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.initialization import Initialization
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.util.display.multi import MultiObjectiveOutput


class ParetoES(Algorithm):
    """(μ + μ) Pareto evolution strategy with a shrinking Gaussian step."""

    def __init__(self, pop_size: int, sigma: float, decay: float) -> None:
        super().__init__(output=MultiObjectiveOutput())
        self.pop_size = pop_size
        self.sigma = sigma
        self.decay = decay
        self.survival = RankAndCrowding()
        self.initialization = Initialization(FloatRandomSampling())

    def _remaining(self) -> int | None:
        if isinstance(self.termination, MaximumFunctionCallTermination):
            return int(self.termination.n_max_evals - self.evaluator.n_eval)
        return None

    def _initialize_infill(self) -> Population:
        return self.initialization.do(
            self.problem, self.pop_size, algorithm=self, random_state=self.random_state
        )

    def _initialize_advance(self, infills: Any = None, **kwargs: Any) -> None:
        self.pop = self.survival.do(
            self.problem, infills, n_survive=self.pop_size, random_state=self.random_state
        )

    def _infill(self) -> Population:
        xl, xu = self.problem.bounds()
        n = self.pop_size
        left = self._remaining()
        if left is not None:
            n = max(1, min(n, left))
        parents = self.pop.get("X")[:n]
        step = self.sigma * (self.decay ** (self.n_iter - 1)) * (xu - xl)
        children = parents + self.random_state.normal(size=parents.shape) * step
        return Population.new(X=np.clip(children, xl, xu))

    def _advance(self, infills: Any = None, **kwargs: Any) -> None:
        merged = Population.merge(self.pop, infills)
        self.pop = self.survival.do(
            self.problem, merged, n_survive=self.pop_size, random_state=self.random_state
        )

    def _set_optimum(self) -> None:
        pop = self.pop
        cv = pop.get("CV").reshape(-1)
        feasible = pop[cv <= 0]
        if len(feasible) == 0:
            self.opt = Population.empty()
            return
        keep = moocore.is_nondominated(feasible.get("F"))
        self.opt = feasible[keep]


def make_pareto_es(pop_size: int = 100, sigma: float = 0.1, decay: float = 0.995) -> ParetoES:
    """(μ + μ) Pareto evolution strategy: Gaussian mutation, rank-and-crowding survival."""
    if isinstance(pop_size, bool) or not isinstance(pop_size, int) or pop_size < 2:
        raise ValueError(f"pop_size={pop_size!r} must be an integer >= 2")
    if not 0 < sigma <= 1:
        raise ValueError(f"sigma={sigma!r} must lie in (0, 1] (a fraction of the bounds' width)")
    if not 0 < decay <= 1:
        raise ValueError(f"decay={decay!r} must lie in (0, 1]")
    return ParetoES(pop_size, float(sigma), float(decay))


make_pareto_es.trajbench_info = {  # type: ignore[attr-defined]
    "constraints": "constrained domination in rank-and-crowding survival (pymoo)",
    "tags": ("example",),
}


class Truss(Problem):
    """Two-bar truss: x = (x1, x2, y) with bar areas x1, x2 (m²) and height y (m).

    f1 = x1 √(16 + y²) + x2 √(1 + y²)                (volume, m³)
    f2 = max(σ_AC, σ_BC), σ_AC = 20 √(16 + y²) / (y x1), σ_BC = 80 √(1 + y²) / (y x2)   (kPa)
    g1 = f2 − max_stress ≤ 0
    """

    def __init__(self, max_stress: float = 1e5) -> None:
        super().__init__(
            n_var=3, n_obj=2, n_ieq_constr=1, xl=[1e-5, 1e-5, 1.0], xu=[0.01, 0.01, 3.0]
        )
        self.max_stress = max_stress

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        x1, x2, y = x[:, 0], x[:, 1], x[:, 2]
        volume = x1 * np.sqrt(16 + y**2) + x2 * np.sqrt(1 + y**2)
        stress = np.maximum(20 * np.sqrt(16 + y**2) / (y * x1), 80 * np.sqrt(1 + y**2) / (y * x2))
        out["F"] = np.column_stack([volume, stress])
        out["G"] = (stress - self.max_stress)[:, None]


def make_truss(max_stress: float = 1e5) -> Truss:
    """Two-bar truss design (Deb et al. 2000): volume against the larger bar stress."""
    if not max_stress > 0:
        raise ValueError(f"max_stress={max_stress!r} must be > 0 (kPa)")
    return Truss(float(max_stress))


make_truss.trajbench_info = {  # type: ignore[attr-defined]
    "objectives": ("volume (m³)", "largest bar stress (kPa)"),
    "tags": ("example",),
}


def epsilon_plus(front: np.ndarray, reference: np.ndarray) -> float:
    """Additive epsilon indicator: the smallest shift that makes the front weakly dominate
    every reference point (normalised objectives; lower is better)."""
    return float(moocore.epsilon_additive(front, ref=reference))


epsilon_plus.trajbench_info = {  # type: ignore[attr-defined]
    "higher_is_better": False,
    "pareto_compliant": True,
}
