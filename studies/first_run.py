"""Does a fresh process charge one-time costs to its first run? (docs/experiments.md)

    python -m studies.first_run [--algo agemoea] [--problem paper] [--seeds 4] [--budget 5000]

Runs ``--seeds`` cells of one optimiser one after the other in this process, as a worker of
``bench run`` does, twice: in a fresh subprocess with the set-up's warm-up (the default), and
in another one with the warm-up switched off. Prints, for both, each run's set-up and
algorithm seconds (the optimiser's own time, evaluations and harness excluded) and the first
run's algorithm seconds over the median of the later ones: about 1 when one-time costs (such
as AGE-MOEA's numba compilation) stay in set-up.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile

import numpy as np

_CHILD = """
import json, sys
from benchmark import Experiment
from benchmark.experiments import runner
algo, problem, seeds, budget, warm, out = sys.argv[1:7]
if warm == "off":
    runner.warm_up = lambda config, problem: None
exp = Experiment(name="first-run", out=out, problems=[problem], algorithms=[algo],
                 seeds=int(seeds), budget=int(budget))
from benchmark.experiments.cells import plan
rows = []
for cell in plan(exp):
    r = runner.execute(cell.key, cell.config)
    rows.append((r.timings["setup_seconds"], r.timings["algorithm_seconds"]))
print(json.dumps(rows))
"""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="agemoea")
    parser.add_argument("--problem", default="paper")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--budget", type=int, default=5000)
    args = parser.parse_args(argv)
    if args.seeds < 2:
        parser.error(f"--seeds={args.seeds}: give at least 2 (a first run and a later one)")
    with tempfile.TemporaryDirectory(prefix="trajbench-first-run-") as out:
        for warm in ("on", "off"):
            cmd = [sys.executable, "-c", _CHILD, args.algo, args.problem, str(args.seeds),
                   str(args.budget), warm, out]  # fmt: skip
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=3600, check=False)
            if done.returncode != 0:
                sys.exit(f"the {warm} run failed:\n{done.stderr}")
            rows = json.loads(done.stdout.strip().splitlines()[-1])
            setup = ", ".join(f"{s:.3f}" for s, _ in rows)
            algorithm = ", ".join(f"{a:.3f}" for _, a in rows)
            ratio = rows[0][1] / float(np.median([a for _, a in rows[1:]]))
            print(
                f"warm-up {warm}: set-up s [{setup}], algorithm s [{algorithm}]; first run / "
                f"median of the later ones = {ratio:.2f}"
            )


if __name__ == "__main__":
    main()
