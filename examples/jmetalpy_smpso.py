"""jMetalPy's SMPSO under the protocol of our SMPSO validation (docs/optimisers.md).

Run it in an environment with jMetalPy (not a trajbench dependency)::

    pip install jmetalpy==1.10.0
    python examples/jmetalpy_smpso.py            # ZDT1, ZDT4, DTLZ1, DTLZ2, seeds 1..5

Swarm 100, crowding-distance leader archive 100, 25,000 evaluations, polynomial mutation
(η = 20, probability 1/n_var), seeds 1..N. Every random draw comes from one
``numpy.random.Generator`` per run, handed to the algorithm *and* to the mutation: jMetalPy's
``PolynomialMutation(rng=None)`` otherwise draws from a generator of its own that no seed
reaches. The hypervolume is that of the final leader archive after normalising by the
analytic front's ideal and nadir (ZDT: [0, 1]², DTLZ1: [0, 0.5]³, DTLZ2: [0, 1]³), against
the reference point 1.1, as ``bench validate --normalise front`` computes it for our entries.
"""

from __future__ import annotations

import argparse
import random
import time

import numpy as np
from moocore import hypervolume

#: problem → (jMetalPy class name, module, ideal, nadir of the analytic front)
PROBLEMS = {
    "zdt1": ("ZDT1", "zdt", 0.0, 1.0),
    "zdt4": ("ZDT4", "zdt", 0.0, 1.0),
    "dtlz1": ("DTLZ1", "dtlz", 0.0, 0.5),
    "dtlz2": ("DTLZ2", "dtlz", 0.0, 1.0),
}


def run(problem: str, seed: int, budget: int = 25_000, swarm: int = 100) -> float:
    """Normalised hypervolume of one jMetalPy SMPSO run (seed ``seed``)."""
    import importlib

    from jmetal.algorithm.multiobjective.smpso import SMPSO
    from jmetal.operator.mutation import PolynomialMutation
    from jmetal.util.archive import CrowdingDistanceArchive
    from jmetal.util.termination_criterion import StoppingByEvaluations

    cls, module, lo, hi = PROBLEMS[problem]
    mop = getattr(importlib.import_module(f"jmetal.problem.multiobjective.{module}"), cls)()
    rng = np.random.default_rng(seed)
    random.seed(seed)  # anything jMetalPy still draws from the standard library
    n_var = mop.number_of_variables()
    algo = SMPSO(
        problem=mop,
        swarm_size=swarm,
        mutation=PolynomialMutation(probability=1.0 / n_var, distribution_index=20.0, rng=rng),
        leaders=CrowdingDistanceArchive(swarm),
        termination_criterion=StoppingByEvaluations(max_evaluations=budget),
        rng=rng,
    )
    algo.run()
    f = np.array([s.objectives for s in algo.result()], dtype=float)
    f = (f - lo) / (hi - lo)
    return float(hypervolume(f, ref=np.full(f.shape[1], 1.1))) if len(f) else 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", action="append", choices=sorted(PROBLEMS))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--budget", type=int, default=25_000)
    args = parser.parse_args()
    print("| problem | median | IQR | runs (seeds 1..N) | seconds |")
    print("|---|---|---|---|---|")
    for problem in args.problem or list(PROBLEMS):
        start = time.perf_counter()
        hv = [run(problem, s, args.budget) for s in range(1, args.seeds + 1)]
        q1, med, q3 = np.percentile(hv, [25, 50, 75])
        runs = " ".join(f"{v:.4f}" for v in hv)
        secs = time.perf_counter() - start
        print(f"| {problem} | {med:.4f} | {q3 - q1:.4f} | {runs} | {secs:.0f} |", flush=True)


if __name__ == "__main__":
    main()
