"""Compare two optimisers with the Python API: a summary table and a front figure.

    python examples/compare.py                      # NSGA-II against the paper's MOPSO on ZDT1
    python examples/compare.py --budget 2000 --seeds 3 --out /tmp/cmp

Writes ``summary.csv`` and ``fronts.png`` into the experiment folder (``OUT/compare``) and
prints the hypervolume rows of the summary.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from benchmark import Experiment, run_experiment
from benchmark.figures import views


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", default="zdt1")
    parser.add_argument(
        "--algorithms", default="nsga2,mopso", help="two (or more) names, comma-separated"
    )
    parser.add_argument("--budget", type=int, default=10_000)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument(
        "--out", default=None, help="results folder (default: the project's results/)"
    )
    args = parser.parse_args(argv)

    experiment = Experiment(
        name="compare",
        out=args.out,
        problems=[args.problem],
        algorithms=args.algorithms.split(","),
        seeds=args.seeds,
        budget=args.budget,
    )
    results = run_experiment(experiment, jobs=1, progress=True)

    summary = results.summary()
    summary.to_csv(results.directory / "summary.csv", index=False)
    figure = views.fronts(results)
    figure.savefig(results.directory / "fronts.png", dpi=120, bbox_inches="tight")

    hv = summary[summary.indicator == "hv"]
    print(
        hv[["algorithm", "n", "median", "iqr", "p_holm", "a12", "friedman_rank"]].to_string(
            index=False
        )
    )
    print(f"summary.csv and fronts.png in {results.directory}")
    return results.directory


if __name__ == "__main__":
    main()
