"""The ``bench`` command line.

``run`` (experiments into the run store), ``report`` (indicators and statistics), ``plot``
(figures), ``list`` (registered problems and algorithms), and the measurement commands
``perf``, ``overhead``, ``calibrate``, ``convergence`` and ``validate``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with our exit status 2 and a one-line error for bad input."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"bench: error: {message}\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be >= 1")
    return value


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bench",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "trajbench: compare multi-objective optimisers on obstacle-avoiding trajectory\n"
            "planning for a 7-DOF arm (Liu et al., Mech. Sci. 13, 2022) and on ZDT/DTLZ."
        ),
        epilog="""examples:
  bench run --algo mopso --seeds 10            the paper problem, 10 seeds, into results/default
  bench run --algo mopso,nsga2,moead --name cmp --jobs 2
  bench run --config experiment.toml --scheduler tcp://scheduler-host:8786
  bench report --name cmp --format markdown    indicators, statistics; tables in results/cmp/report
  bench plot --name cmp                        figures in results/cmp/plots
  bench list -v                                problems and algorithms with their options

Runs are stored one per (problem, algorithm, seed) keyed by their resolved configuration;
re-running a command skips what is stored. Exit status: 0 success, 1 some runs raised (they
are recorded), 2 bad input (nothing written). Run `bench COMMAND -h` for each command.""",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p_run = sub.add_parser(
        "run",
        help="run an experiment: problems x algorithms x seeds, stored under results/",
        description=(
            "Run every (problem, algorithm, seed) cell at one evaluation budget and store each "
            "run under OUT/NAME/runs/. Finished runs are skipped, so re-running the same command "
            "after a crash completes the experiment. Defaults: problem paper, algorithm mopso, "
            "10 seeds, budget 20000 evaluations, each algorithm's default population (100)."
        ),
    )
    p_run.add_argument(
        "--problem",
        action="append",
        default=None,
        metavar="NAME",
        help="problem (repeatable or comma list; default paper)",
    )
    p_run.add_argument(
        "--algo",
        action="append",
        default=None,
        metavar="NAME",
        help="algorithm (repeatable or comma list; default mopso)",
    )
    p_run.add_argument(
        "--seeds", type=int, default=None, metavar="N", help="seed indices 0..N-1 (default 10)"
    )
    p_run.add_argument(
        "--seed-list", default=None, metavar="I,J,..", help="explicit seed indices, e.g. 0,3,7"
    )
    p_run.add_argument(
        "--master-seed", type=int, default=None, help="master seed of the SeedSequence (default 0)"
    )
    p_run.add_argument(
        "--budget",
        type=int,
        default=None,
        metavar="EVALS",
        help="evaluations per run (default 20000)",
    )
    p_run.add_argument(
        "--pop",
        type=int,
        default=None,
        metavar="SIZE",
        help="pop_size of every algorithm (default: each algorithm's own, 100 for all but mopso-paper)",
    )
    p_run.add_argument(
        "--checkpoints",
        type=int,
        default=None,
        help="archive snapshots per run for anytime curves (default 20)",
    )
    p_run.add_argument(
        "--preset",
        default=None,
        help="'paper': the paper's scale (pop 1000, repository 1500, 101000 evaluations)",
    )
    p_run.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="results folder (default: the project's results/, or $TRAJBENCH_RESULTS)",
    )
    p_run.add_argument(
        "--name",
        default=None,
        metavar="EXPERIMENT",
        help="experiment name = subfolder (default 'default')",
    )
    p_run.add_argument(
        "--jobs",
        type=_positive_int,
        default=1,
        metavar="N",
        help="local worker processes (default 1)",
    )
    p_run.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler, e.g. tcp://host:8786",
    )
    p_run.add_argument(
        "--config", default=None, metavar="FILE.toml", help="experiment file; flags override it"
    )
    p_run.add_argument("--quiet", action="store_true", help="no progress display")
    p_run.set_defaults(func=_cmd_run)

    p_rep = sub.add_parser(
        "report",
        help="indicators and statistics from the stored fronts",
        description=(
            "Compute hv, rel_hv, gspread and igd_plus for every stored run of an experiment "
            "(normalised by the reference set's ideal and nadir: the analytic front, or the "
            "non-dominated union of all runs for the robot problem), and a summary with median, "
            "IQR, mean, std, Holm-corrected Wilcoxon rank-sum p-values and Vargha-Delaney A12 "
            "against the best algorithm, and Friedman average ranks. Tables and the reference "
            "sets are written to OUT/NAME/report/. gspread is not Pareto compliant."
        ),
    )
    p_rep.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="results folder (default: the project's results/, or $TRAJBENCH_RESULTS)",
    )
    p_rep.add_argument(
        "--name", default="default", metavar="EXPERIMENT", help="experiment (default 'default')"
    )
    p_rep.add_argument(
        "--format",
        choices=["table", "csv", "markdown", "latex"],
        default="table",
        help="table (default), csv (the tidy table), markdown or latex",
    )
    p_rep.set_defaults(func=_cmd_report)

    p_plot = sub.add_parser(
        "plot",
        help="figures from the stored runs (fronts, anytime curves, box plots, trajectories)",
        description="Draw, from the run store only, the Pareto fronts, anytime hypervolume and "
        "minimum-objective curves, indicator box plots and, for robot problems, the trajectory "
        "and arm snapshots of chosen solutions, as PNG and PDF under OUT/NAME/plots/.",
    )
    p_plot.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="results folder (default: the project's results/, or $TRAJBENCH_RESULTS)",
    )
    p_plot.add_argument(
        "--name", default="default", metavar="EXPERIMENT", help="experiment (default 'default')"
    )
    p_plot.add_argument(
        "--runs",
        choices=["best", "all"],
        default="best",
        help="fronts of the best-median run (default) or all runs",
    )
    p_plot.add_argument(
        "--pick",
        action="append",
        choices=["knee", "min-f1", "min-f2", "min-f3"],
        default=None,
        help="solutions to decode (default knee, min-f2, min-f3)",
    )
    p_plot.set_defaults(func=_cmd_plot)

    p_list = sub.add_parser("list", help="show the registered problems and algorithms")
    p_list.add_argument(
        "-v", "--verbose", action="store_true", help="also list every option with its default"
    )
    p_list.set_defaults(func=_cmd_list)

    p_perf = sub.add_parser(
        "perf",
        help="measure rollouts/s of the compiled, VM and NumPy evaluators",
        description=(
            "Measure, in one process, the rollouts per second of the compiled CasADi path, of "
            "CasADi's virtual machine and of a plain NumPy implementation vectorised over the "
            "population, the one-time compile time and the peak memory."
        ),
    )
    p_perf.add_argument("--problem", default="paper", help="robot problem (default: paper)")
    p_perf.add_argument(
        "--pop", type=_positive_int, default=1000, help="population size (default 1000)"
    )
    p_perf.add_argument(
        "--steps", type=_positive_int, default=400, help="time steps N (default 400)"
    )
    p_perf.add_argument(
        "--repeats", type=_positive_int, default=5, help="timed repeats, best kept (default 5)"
    )
    p_perf.add_argument(
        "--threads", type=_positive_int, default=None, help="worker threads (default: all cores)"
    )
    p_perf.add_argument(
        "--numpy-pop",
        type=_positive_int,
        default=None,
        help="rollouts for the NumPy baseline (default: --pop)",
    )
    p_perf.add_argument(
        "--json", metavar="FILE", default=None, help="also write the figures as JSON"
    )
    p_perf.set_defaults(func=_cmd_perf)

    p_cal = sub.add_parser(
        "calibrate",
        help="reproduce the calibration figures of the reconstructed arm (spec §9)",
        description="Feasible fraction, clearance quantiles, joint-limit violations and the "
        "reference paths of spec §9, measured on uniform random decision vectors.",
    )
    p_cal.add_argument(
        "--problem", action="append", default=None, help="paper and/or paper-tight (default both)"
    )
    p_cal.add_argument("--samples", type=_positive_int, default=400, help="random ξ (default 400)")
    p_cal.add_argument(
        "--seed", type=int, default=0, help="seed of numpy.random.default_rng (default 0)"
    )
    p_cal.set_defaults(func=_cmd_calibrate)

    p_conv = sub.add_parser(
        "convergence",
        help="grid-convergence study that justifies the default number of steps (spec §4)",
        description="For each grid N, the share of random ξ whose f1, f3 are within 1%% and f2 "
        "within 2%% of the grid 10x finer, and how many feasibility verdicts change.",
    )
    p_conv.add_argument("--problem", default="paper", help="robot problem (default paper)")
    p_conv.add_argument(
        "--grids", default="100,200,400,800", help="comma list of N (default 100,200,400,800)"
    )
    p_conv.add_argument("--samples", type=_positive_int, default=300, help="random ξ (default 300)")
    p_conv.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p_conv.set_defaults(func=_cmd_convergence)

    p_over = sub.add_parser(
        "overhead",
        help="the MOPSO's own time per iteration against one swarm evaluation",
        description="Time mopso-paper (n_P = 1000, n_R = 1500) per iteration on a robot problem, "
        "split into evaluation and the algorithm's own work, and the repository's worst case.",
    )
    p_over.add_argument("--problem", default="paper", help="robot problem (default paper)")
    p_over.add_argument(
        "--iterations",
        type=_positive_int,
        default=20,
        help="iterations after the initial swarm (default 20)",
    )
    p_over.set_defaults(func=_cmd_overhead)

    p_val = sub.add_parser(
        "validate",
        help="hypervolume of every optimiser on ZDT/DTLZ (median, IQR over seeds)",
        description="Run every registered optimiser on test problems with analytic fronts at "
        "the reference protocol (25,000 evaluations, population 100, seeds 1..10, HV at 1.1) "
        "and print a markdown table of median (IQR).",
    )
    p_val.add_argument(
        "--algo",
        action="append",
        default=None,
        help="algorithm (repeatable; default: all but mopso-paper)",
    )
    p_val.add_argument(
        "--problem",
        action="append",
        default=None,
        help="problem (repeatable; default ZDT1,2,4,6, DTLZ1-4)",
    )
    p_val.add_argument("--seeds", type=_positive_int, default=10, help="seeds 1..N (default 10)")
    p_val.add_argument(
        "--budget", type=_positive_int, default=25_000, help="evaluations per run (default 25000)"
    )
    p_val.add_argument(
        "--pop", type=_positive_int, default=100, help="population/archive (default 100)"
    )
    p_val.add_argument("--jobs", type=_positive_int, default=1, help="worker processes (default 1)")
    p_val.add_argument(
        "--out", default=None, metavar="FILE", help="also write the markdown table here"
    )
    p_val.add_argument("--quiet", action="store_true", help="no per-run progress lines")
    p_val.set_defaults(func=_cmd_validate)
    return parser


def _cmd_run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..experiments.campaign import run_campaign
    from ..experiments.config import ConfigError, build_experiment, load_toml
    from ..store import StoreError

    try:
        data = load_toml(Path(args.config)) if args.config else None
        exp = build_experiment(
            data,
            name=args.name,
            out=args.out,
            problem_names=args.problem,
            algorithm_names=args.algo,
            seeds=args.seeds,
            seed_list=args.seed_list,
            master_seed=args.master_seed,
            budget=args.budget,
            pop=args.pop,
            checkpoints=args.checkpoints,
            preset=args.preset,
            source=args.config or "command line",
        )
    except ConfigError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    scheduler = None
    if args.scheduler:
        try:
            from distributed import Client

            scheduler = Client(args.scheduler, timeout=15)
        except (OSError, TimeoutError, ValueError) as exc:
            print(
                f"bench: error: cannot reach the Dask scheduler {args.scheduler!r} ({exc}); check --scheduler",
                file=sys.stderr,
            )
            return EXIT_USAGE
    try:
        from ..store import RunStore

        RunStore(exp.directory).ensure_writable()
        cells = len(exp.cells())
        if not args.quiet:
            print(
                f"experiment {exp.name!r}: {len(exp.problems)} problem(s) x {len(exp.algorithms)} algorithm(s) "
                f"x {len(exp.seeds)} seed(s) = {cells} runs, budget {exp.budget}, "
                f"pop {exp.pop if exp.pop is not None else 'per algorithm'} -> {exp.directory}",
                file=sys.stderr,
            )
        summary = run_campaign(
            exp,
            jobs=args.jobs,
            scheduler=scheduler,
            progress=sys.stderr.isatty() and not args.quiet,
        )
    except StoreError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        if scheduler is not None:
            scheduler.close()
    print(
        f"{summary.ran} run(s) done ({summary.errors} error(s)), {summary.skipped_done} already stored, "
        f"{summary.skipped_busy} in progress elsewhere; {summary.seconds:.1f} s; store: {exp.directory}"
    )
    return 1 if summary.errors else 0


def _cmd_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..analysis.report import build_report, render, write_report
    from ..experiments.config import default_results_dir

    root = (Path(args.out) if args.out else default_results_dir()) / args.name
    try:
        tidy, summary, refs = build_report(root)
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    try:
        where = write_report(root, tidy, summary, refs)
    except OSError as exc:
        print(
            f"bench: error: cannot write the report under {str(root)!r}: {exc.strerror}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if args.format == "csv":
        sys.stdout.write(tidy.to_csv(index=False))
        return 0
    print(render(summary, args.format))
    kinds = ", ".join(f"{k}: {r.kind} ({len(r.points)} points)" for k, r in sorted(refs.items()))
    print(f"\nreference sets: {kinds}; tables in {where}", file=sys.stderr)
    print("note: gspread measures spread only and is not Pareto compliant", file=sys.stderr)
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..experiments.config import default_results_dir
    from ..figures.plots import make_plots

    root = (Path(args.out) if args.out else default_results_dir()) / args.name
    try:
        paths = make_plots(root, args.runs, tuple(args.pick or ("knee", "min-f2", "min-f3")))
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    for p in paths:
        if p.suffix == ".png":
            print(p)
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    import algorithms
    import problems

    print("problems:")
    for name in problems.names():
        entry = problems.describe(name)
        print(f"  {name:14s} {entry.description}")
        if args.verbose:
            for opt, default in entry.options.items():
                print(f"      {opt} = {default!r}")
    print("algorithms:")
    for name in algorithms.names():
        alg = algorithms.describe(name)
        print(f"  {name:14s} {alg.description}")
        if args.verbose:
            print(f"      constraints: {alg.constraints}")
            for opt, default in alg.options.items():
                print(f"      {opt} = {default!r}")
    return 0


def _writable_file(path: str) -> bool:
    """Whether ``path`` can be created or replaced (checked before long work starts)."""
    import os
    from pathlib import Path

    parent = Path(path).resolve().parent
    return parent.is_dir() and os.access(parent, os.W_OK) and not Path(path).is_dir()


def _cmd_perf(args: argparse.Namespace) -> int:
    from ..studies.perf import measure, to_json

    if args.json and not _writable_file(args.json):
        print(
            f"bench: error: --json {args.json!r} cannot be written; choose another path",
            file=sys.stderr,
        )
        return EXIT_USAGE

    def progress(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        report = measure(
            args.problem,
            population=args.pop,
            n_steps=args.steps,
            repeats=args.repeats,
            threads=args.threads,
            numpy_pop=args.numpy_pop,
            progress=progress,
        )
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    print("\n".join(report.lines()))
    if args.json:
        from pathlib import Path

        Path(args.json).write_text(to_json(report))
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from ..studies.calibration import calibrate

    for name in args.problem or ["paper", "paper-tight"]:
        try:
            print("\n".join(calibrate(name, n=args.samples, seed=args.seed).lines()))
        except ValueError as exc:
            print(f"bench: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
    return 0


def _cmd_convergence(args: argparse.Namespace) -> int:
    from ..studies.calibration import convergence

    try:
        grids = tuple(int(v) for v in args.grids.split(","))
    except ValueError:
        print(
            f"bench: error: --grids {args.grids!r} must be a comma list of integers",
            file=sys.stderr,
        )
        return EXIT_USAGE
    print(f"{args.problem}: {args.samples} uniform ξ (seed {args.seed}), each grid vs 10x finer")
    try:
        for row in convergence(args.problem, grids=grids, n=args.samples, seed=args.seed):
            print(row.line())
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return 0


def _cmd_overhead(args: argparse.Namespace) -> int:
    from ..studies.overhead import measure

    try:
        report = measure(args.problem, args.iterations)
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    print("\n".join(report.lines()))
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    import algorithms
    import problems

    from ..studies.validation import DEFAULT_PROBLEMS, markdown_table, validate

    try:
        algs = args.algo or [n for n in algorithms.names() if n != "mopso-paper"]
        for a in algs:
            algorithms.describe(a)
        probs = args.problem or list(DEFAULT_PROBLEMS)
        for p in probs:
            problems.describe(p)
    except ValueError as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return EXIT_USAGE

    if args.out and not _writable_file(args.out):
        print(
            f"bench: error: --out {args.out!r} cannot be written; choose another path",
            file=sys.stderr,
        )
        return EXIT_USAGE

    def progress(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    results = validate(algs, probs, args.seeds, args.budget, args.pop, args.jobs, progress)
    table = markdown_table(results, probs)
    print(table)
    if args.out:
        from pathlib import Path

        Path(args.out).write_text(table + "\n")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
