"""``bench perf``, ``calibrate``, ``scenes``, ``overhead`` and ``validate``: measurements a
user runs on their own problems and optimisers (docs/measurements.md)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .. import atomic
from ..experiments.options import DEFAULT_ALGORITHM, DEFAULT_BUDGET, ExperimentOptions

if TYPE_CHECKING:
    from problems.measure.perf import RolloutFn

from ._common import (
    EXIT_OK,
    Command,
    UsageError,
    check_writable_file,
    positive_int,
    usage_errors,
)


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def configure_perf(p: argparse.ArgumentParser, numpy_baseline: bool = False) -> None:
    """The arguments of ``bench perf``; with ``numpy_baseline`` also ``--numpy-pop`` (the
    studies' ``python -m studies perf``, which has the NumPy oracle of the tests)."""
    p.add_argument("--problem", default="paper", help="robot problem (default: paper)")
    p.add_argument("--pop", type=positive_int, default=1000, help="population size (default 1000)")
    p.add_argument(
        "--steps", type=positive_int, help="time steps N (default: the problem's own grid)"
    )
    p.add_argument(
        "--repeats", type=positive_int, default=5, help="timed repeats, best kept (default 5)"
    )
    p.add_argument("--threads", type=positive_int, help="worker threads (default: all cores)")
    if numpy_baseline:
        p.add_argument(
            "--numpy-pop",
            type=positive_int,
            help="rollouts for the NumPy baseline (default: --pop)",
        )
    p.add_argument("--json", metavar="FILE", help="also write the figures to this JSON file")
    p.add_argument(
        "--suite",
        help="instead: rollouts/s of one instance per arm and family of this robot suite "
        "(e.g. trajectory-v1) beside --problem, in one process",
    )


def run_perf(args: argparse.Namespace, numpy_rollout: RolloutFn | None = None) -> int:
    """``bench perf``; with ``numpy_rollout`` (``(robot, settings, x) -> (F, G)``) also the
    rollouts/s of that implementation and its agreement with the compiled path."""
    from problems.measure.perf import measure, suite_rate_lines, suite_rates, to_json

    from .. import plugins

    check_writable_file(args.json, "--json")
    common = {"population": args.pop, "repeats": args.repeats, "threads": args.threads}
    plugins.resolve("problems", args.problem)  # a cell file or a plug-in is registered first
    if args.suite:
        plugins.resolve("suites", args.suite)  # a suite file too
    with usage_errors():
        if args.suite:
            rates = suite_rates(args.suite, baseline=args.problem, progress=_progress, **common)
            lines = suite_rate_lines(rates, args.pop)
            text = json.dumps([dataclasses.asdict(r) for r in rates], indent=1)
        else:
            report = measure(
                args.problem,
                n_steps=args.steps,
                numpy_pop=getattr(args, "numpy_pop", None),
                numpy_rollout=numpy_rollout,
                progress=_progress,
                **common,
            )
            lines, text = report.lines(), to_json(report)
    print("\n".join(lines))
    if args.json:
        atomic.write_text(args.json, text)
    return EXIT_OK


def _configure_calibrate(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--problem",
        action="append",
        help="robot problem, repeatable: paper, paper-tight, panda, panda-shelf "
        "(default: paper and paper-tight)",
    )
    p.add_argument(
        "--suite",
        help="a frozen trajectory suite (trajectory-v1): print its per-instance calibration "
        "table (the recorded figures, docs/suite.md) instead",
    )
    p.add_argument(
        "--instance",
        action="append",
        help="with --suite: only this instance, repeatable (e.g. paper/sphere/easy/0)",
    )
    p.add_argument(
        "--remeasure",
        action="store_true",
        help="with --suite: replay and evaluate every instance again and say whether its "
        "figures equal the recorded ones (exit 1 if any differs)",
    )
    p.add_argument("--samples", type=positive_int, default=400, help="random ξ (default 400)")
    p.add_argument(
        "--seed", type=int, default=0, help="seed of numpy.random.default_rng (default 0)"
    )


def _calibrate(args: argparse.Namespace) -> int:
    from problems.measure.calibration import calibrate, suite_table

    if args.suite is None:
        if args.instance or args.remeasure:
            raise UsageError("--instance and --remeasure need --suite (e.g. --suite trajectory-v1)")
        from .. import plugins

        for name in args.problem or ["paper", "paper-tight"]:
            with usage_errors():
                plugins.resolve("problems", name)  # a module:callable problem is registered here
                print("\n".join(calibrate(name, n=args.samples, seed=args.seed).lines()))
        return EXIT_OK
    if args.problem:
        raise UsageError("give --suite or --problem, not both")
    with usage_errors():
        from problems.families.suite import check_suite_name, load_suite, parse_id

        check_suite_name(args.suite)
        for ident in args.instance or ():
            parse_id(args.suite, ident)
        load_suite(args.suite)
    lines, differ = suite_table(args.suite, remeasure=args.remeasure, instances=args.instance)
    print("\n".join(lines))
    if args.remeasure:
        n = len(lines) - 2
        print(f"re-measured {n} instance(s): {n - differ} equal, {differ} differ")
        return 1 if differ else EXIT_OK
    return EXIT_OK


def _configure_scenes(p: argparse.ArgumentParser) -> None:
    p.add_argument("--suite", default="trajectory-v1", help="frozen suite (default trajectory-v1)")
    p.add_argument(
        "--problem",
        action="append",
        metavar="NAME",
        help="instead: the scene of this robot problem, a built-in one or a cell file "
        "(FILE.toml), repeatable",
    )
    p.add_argument(
        "--out",
        type=Path,
        help="folder for the figures (default: <results>/scenes, see docs/store.md)",
    )
    p.add_argument(
        "--instances",
        type=positive_int,
        default=3,
        help="instances drawn beside each family's nominal scene (default 3: one per tier)",
    )


def _scenes(args: argparse.Namespace) -> int:
    from ..figures.output import save_figure
    from ..paths import results_dir

    with usage_errors():
        from problems.families import ARMS, FAMILIES, TIERS
        from problems.families.suite import load_suite

        suite = load_suite(args.suite)
    out = args.out if args.out is not None else results_dir() / "scenes"
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not (existing.is_dir() and os.access(existing, os.W_OK)):
        raise UsageError(f"--out {str(out)!r} cannot be written; choose another folder")
    from ..figures.scenes import family_figure

    out.mkdir(parents=True, exist_ok=True)
    if args.problem:
        return _problem_scenes(args.problem, out)
    for arm in ARMS:
        for family in FAMILIES:
            # one instance per tier in turn (index 0 first), so the few drawn span the tiers
            ids = [f"{arm}/{family}/{t}/{i}" for i in range(99) for t in TIERS]
            picked = [suite[i] for i in ids if i in suite][: args.instances]
            fig = family_figure(arm, family, picked)
            for path in save_figure(fig, out, f"{args.suite}_{arm}_{family}"):
                print(path)
    return EXIT_OK


def _problem_scenes(names: list[str], out: Path) -> int:
    from problems.planning.problem import TrajectoryProblem

    from .. import plugins
    from ..figures.output import save_figure, slug
    from ..figures.scenes import problem_figure

    for name in names:
        with usage_errors():
            entry = plugins.resolve("problems", name)
        if "robot" not in entry.tags:
            raise UsageError(f"--problem {name!r} is not a robot problem: it has no scene to draw")
        with usage_errors():
            problem = entry.factory(backend="vm")
        if not isinstance(problem, TrajectoryProblem):
            raise UsageError(f"--problem {name!r} is not a trajectory problem: no scene to draw")
        for path in save_figure(problem_figure(problem, name), out, f"scene_{slug(name)}"):
            print(path)
    return EXIT_OK


def _configure_overhead(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--algo",
        metavar="NAME[,NAME...]|all",
        default=DEFAULT_ALGORITHM,
        help="algorithms to time, comma-separated (plug-ins too), or all: every one not "
        f"tagged paper-scale (default {DEFAULT_ALGORITHM})",
    )
    p.add_argument("--problem", default="paper", help="problem (default paper)")
    p.add_argument(
        "--pop",
        type=positive_int,
        help="pop_size of every algorithm (default 100; a paper-scale entry keeps its own)",
    )
    p.add_argument(
        "--budget",
        type=positive_int,
        default=DEFAULT_BUDGET,
        help=f"evaluations per run (default {DEFAULT_BUDGET})",
    )
    p.add_argument("--seed", type=int, default=0, help="the campaign's seed index (default 0)")
    default = ExperimentOptions.checkpoints
    p.add_argument(
        "--checkpoints",
        type=positive_int,
        default=default,
        help=f"archive snapshots per run (default {default}, as bench run)",
    )
    p.add_argument(
        "--implementation",
        choices=("default", "reference", "both"),
        default="default",
        help="the registry's implementation, the pymoo flow it reproduces "
        "(algorithms.create_reference), or both side by side (default: default)",
    )
    p.add_argument(
        "--reference",
        dest="implementation",
        action="store_const",
        const="reference",
        help="the same as --implementation reference",
    )
    p.add_argument(
        "--repeats",
        type=positive_int,
        default=1,
        help="runs per algorithm and implementation, the fastest kept (default 1)",
    )
    p.add_argument(
        "--markdown",
        nargs="?",
        const="-",
        metavar="FILE",
        help="print the table as markdown (and write it to FILE when given)",
    )


def _overhead(args: argparse.Namespace) -> int:
    from ..measure import overhead

    if args.markdown not in (None, "-"):
        check_writable_file(args.markdown, "--markdown")
    with usage_errors():
        names = overhead.algorithm_names(args.algo)
        rows = overhead.measure_algorithms(
            names,
            args.problem,
            pop=args.pop,
            budget=args.budget,
            seed=args.seed,
            checkpoints=args.checkpoints,
            implementation=args.implementation,
            repeats=args.repeats,
            progress=_progress,
        )
    print(overhead.title(rows))
    if args.markdown is None:
        print("\n".join(overhead.table_lines(rows)))
    else:
        table = overhead.markdown_table(rows)
        print(table)
        if args.markdown != "-":
            atomic.write_text(args.markdown, table + "\n")
    return EXIT_OK


def _configure_validate(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--algo",
        action="append",
        help="algorithm (repeatable; default: every entry not tagged paper-scale)",
    )
    p.add_argument(
        "--problem", action="append", help="problem (repeatable; default ZDT1,2,4,6, DTLZ1-4)"
    )
    p.add_argument("--seeds", type=positive_int, default=10, help="pymoo seeds 1..N (default 10)")
    p.add_argument(
        "--budget", type=positive_int, default=25_000, help="evaluations per run (default 25000)"
    )
    p.add_argument("--pop", type=positive_int, default=100, help="population/archive (default 100)")
    p.add_argument("--jobs", type=positive_int, default=1, help="worker processes (default 1)")
    p.add_argument(
        "--normalise",
        choices=("none", "front"),  # validation.NORMALISATIONS (not imported: the CLI stays light)
        default="none",
        help="none: hypervolume in the objectives' own scale (the reference protocol, default); "
        "front: after scaling by the analytic front's ideal and nadir (the SMPSO validation, "
        "with jMetalPy's measured row beside smpso)",
    )
    p.add_argument("--markdown", metavar="FILE", help="also write the markdown table to this file")
    p.add_argument("--quiet", action="store_true", help="no per-run progress lines")


def _validate(args: argparse.Namespace) -> int:
    from .. import plugins
    from ..measure.validation import (
        DEFAULT_PROBLEMS,
        default_algorithms,
        front_scale,
        markdown_table,
        published_rows,
        validate,
    )

    with usage_errors():
        algs = [a for text in args.algo or [] for a in text.split(",") if a] or default_algorithms()
        for a in algs:
            plugins.resolve("algorithms", a)
        probs = [p for text in args.problem or [] for p in text.split(",") if p]
        probs = probs or list(DEFAULT_PROBLEMS)
        for p in probs:
            plugins.resolve("problems", p)
            if args.normalise == "front":
                front_scale(p)
    check_writable_file(args.markdown, "--markdown")
    results = validate(
        algs,
        probs,
        args.seeds,
        args.budget,
        args.pop,
        args.jobs,
        None if args.quiet else _progress,
        normalise=args.normalise,
    )
    table = markdown_table(results, probs, published_rows(algs, probs, args.normalise))
    print(table)
    if args.markdown:
        atomic.write_text(args.markdown, table + "\n")
    return EXIT_OK


COMMANDS = (
    Command(
        "perf",
        "measure rollouts/s of the compiled evaluators against CasADi's virtual machine",
        "Measure, in one process, the rollouts per second of every compiled CasADi path and "
        "of CasADi's virtual machine, their bitwise agreement, the one-time compile time and "
        "the peak memory.",
        configure_perf,
        run_perf,
    ),
    Command(
        "calibrate",
        "measure a scene's calibration figures (docs/spec.md §9, docs/panda.md)",
        "Collision-free and feasible fractions, clearance quantiles, joint-limit, speed and "
        "torque violations, the straight path (and the paper's S2, S3 on its arm) and the rank "
        "correlations of the objectives, measured on uniform random decision vectors.",
        _configure_calibrate,
        _calibrate,
    ),
    Command(
        "scenes",
        "draw each family's nominal scene and a few instances of a suite at true scale",
        "Per arm and family of a frozen trajectory suite, one figure: the nominal scene and "
        "instances of it (one per tier), each with the arm at its start pose, the obstacles "
        "and the straight decision vector's tool path, in metres at true scale; PNG and PDF.",
        _configure_scenes,
        _scenes,
    ),
    Command(
        "overhead",
        "the optimisers' own time per generation against the evaluations",
        "Run each algorithm once as a campaign's cell runs it and split its wall time per "
        "generation into the evaluation, the harness (the run's archive, snapshots, pymoo's "
        "evaluate interface) and the algorithm (the rest), with the problem's set-up and the "
        "store's write; one row per algorithm.",
        _configure_overhead,
        _overhead,
    ),
    Command(
        "validate",
        "hypervolume of every optimiser on ZDT/DTLZ (median, IQR over seeds)",
        "Run optimisers on test problems with analytic fronts under the reference protocol of "
        "docs/reference-values.md (25,000 evaluations, population 100, pymoo seeds 1..10, "
        "hypervolume of the reported front at 1.1 in the objectives' own scale) and print a "
        "markdown table of median (IQR). This protocol differs from `bench run` on purpose "
        "(raw pymoo seeds, reported front instead of the run's archive) so that its figures "
        "compare with the published ones.",
        _configure_validate,
        _validate,
    ),
)
