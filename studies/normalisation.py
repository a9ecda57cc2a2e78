"""What COCO's normalisation changes, per instance of a suite (docs/runtimes.md).

    python -m studies.normalisation [--suite trajectory-v1] [--out DIR] [--jobs 2]

Runs random search for one generation (``--pop`` evaluations, seed 0) on every member of the
suite, into ``<out>/normalisation-<suite>``, and prints per instance, in Markdown: the
reference set (the one every report uses), its hypervolume under the earlier normalisation
(the reference set's ideal and nadir at 0 and 1, hypervolume at 1.1) and under COCO's
(hypervolume at the nadir, minus the distance outside), and how many of COCO's 58 targets the
run's first feasible point reaches under each; then the ranges, and on how many instances
any feasible point, however far from the front, reaches a target (at 1.1 a point outside the
box scores 0, so its gap is hv(reference), which reaches the target 1 wherever hv(reference)
≤ 1; under COCO's normalisation it scores minus its distance, so no instance has such a
target).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import problems
from benchmark import Experiment, open_results, run_experiment
from benchmark.analysis.references import LEGACY_NORMALISATION, reference_hv
from benchmark.analysis.targets import TARGETS
from benchmark.paths import results_dir


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="trajectory-v1")
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    parser.add_argument("--pop", type=int, default=100, help="the evaluations of the run")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    out = args.out or results_dir()
    name = f"normalisation-{args.suite}"
    exp = Experiment(
        name=name, out=out, suites=[args.suite], algorithms=["random"], seeds=1,
        budget=args.pop, pop=args.pop,
    )  # fmt: skip
    run_experiment(exp, jobs=args.jobs)
    results = open_results(out, name)
    refs = results.reference_sets()
    order = {m.label: i for i, m in enumerate(problems.suite_members(args.suite))}
    rows: list[tuple[str, str, float, float, int | str, int | str]] = []
    for run in sorted(results.runs, key=lambda r: order.get(r.config.problem.label, -1)):
        label = run.config.problem.label
        ref = refs[label]
        old_ref = reference_hv(ref.points, ref.ideal, ref.nadir, LEGACY_NORMALISATION)
        new_ref = reference_hv(ref.points, ref.ideal, ref.nadir)
        arrays = run.archive_arrays()
        if arrays is None:  # a run stored before archive logs: no first point to place
            rows.append((label, ref.name, old_ref, new_ref, "no archive log", ""))
            continue
        entered, _, f = arrays
        if not len(entered):
            rows.append((label, ref.name, old_ref, new_ref, "no feasible point", ""))
            continue
        first = f[entered == entered[0]]  # the first feasible point (raw objectives)
        old_gap = old_ref - reference_hv(first, ref.ideal, ref.nadir, LEGACY_NORMALISATION)
        new_gap = new_ref - reference_hv(first, ref.ideal, ref.nadir)
        rows.append(
            (label, ref.name, old_ref, new_ref, int((TARGETS >= old_gap).sum()),
             int((TARGETS >= new_gap).sum()))
        )  # fmt: skip
    print("| instance | reference | hv (1.1) | hv (COCO) | targets of the first point (1.1) "
          "| (COCO) |")  # fmt: skip
    print("|---|---|--:|--:|--:|--:|")
    for label, source, old_ref, new_ref, before, after in rows:
        print(f"| {label} | {source} | {old_ref:.4f} | {new_ref:.4f} | {before} | {after} |")
    old = np.array([r[4] for r in rows if isinstance(r[4], int)])
    new = np.array([r[5] for r in rows if isinstance(r[5], int)])
    hv = np.array([r[3] for r in rows])
    old_hv = np.array([r[2] for r in rows])
    # at 1.1 a point outside the box scores 0 however far it is: its gap is hv(reference)
    anywhere = int((old_hv <= TARGETS.max()).sum())
    print(
        f"\n{len(rows)} instances; reference hv at 1.1 {old_hv.min():.4f}–{old_hv.max():.4f}, "
        f"under COCO's normalisation {hv.min():.4f}–{hv.max():.4f}; any feasible point, however "
        f"far, reaches a target on {anywhere} instances at 1.1 and on none under COCO's; the "
        "first feasible point of this run reaches some target on "
        f"{int((old > 0).sum())} instances at 1.1 and "
        f"{int((new > 0).sum())} under COCO's normalisation (median {np.median(old):g} and "
        f"{np.median(new):g} of the 58 targets)"
    )


if __name__ == "__main__":
    main()
