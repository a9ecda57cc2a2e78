"""``bench run``, ``report``, ``plot`` and ``list``: thin shells over the Python API."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path
from typing import Any

from ..experiments.options import DEFAULT_BUDGET, DEFAULT_SEEDS, ExperimentOptions
from ._common import (
    EXIT_OK,
    EXIT_RUN_ERRORS,
    Command,
    UsageError,
    add_declared_options,
    add_store_options,
    declared_values,
    positive_float,
    positive_int,
    usage_errors,
)
from .references import add_reference_option, reference_arguments

#: exit status of a campaign stopped by Ctrl-C (128 + SIGINT, as shells report it)
EXIT_SIGINT = 130


def _configure_run(p: argparse.ArgumentParser) -> None:
    # every option of the experiment, as declared in benchmark/experiments/options.py
    add_declared_options(p, ExperimentOptions)
    p.add_argument(
        "--jobs",
        type=positive_int,
        default=1,
        metavar="N",
        help="local worker processes (default 1)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask distributed scheduler, e.g. tcp://host:8786",
    )
    p.add_argument("--config", metavar="FILE.toml", help="experiment file; flags override it")
    p.add_argument("--quiet", action="store_true", help="no progress display")


def _check_flags(values: dict[str, Any]) -> None:
    """The declared rules of the values given as flags, before the registries and the
    evaluators are imported: a bad number is refused at once, with the message the
    experiment would give (a file's values are checked when the experiment is built)."""
    from algorithms.core.options import check_value, declared
    from algorithms.population import check_pop_size

    try:
        for f in declared(ExperimentOptions):
            if values.get(f.name) is not None:
                check_value(f.name, values[f.name], f.metadata)
        if values.get("pop") is not None:
            check_pop_size(values["pop"], "pop")
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _run(args: argparse.Namespace) -> int:
    flags = declared_values(args, ExperimentOptions)
    _check_flags(flags)
    from ..api import run_experiment
    from ..experiments.backends.dask import NoWorkers
    from ..experiments.campaign import Interrupted, stop_on_sigterm
    from ..experiments.config import build_experiment, load_toml

    data = load_toml(Path(args.config)) if args.config else None
    exp = build_experiment(data, source=args.config or "command line", **flags).validate()
    _warn_broken_plugins()
    scheduler = None
    if args.scheduler:
        try:
            from distributed import Client

            scheduler = Client(args.scheduler, timeout=15)
        except (OSError, TimeoutError, ValueError) as exc:
            raise UsageError(
                f"cannot reach the Dask scheduler {args.scheduler!r} ({exc}); check --scheduler"
            ) from None
    try:
        if not args.quiet:
            print(
                f"experiment {exp.name!r}: {len(exp.problem_components)} problem(s) x {len(exp.algorithms)} "
                f"algorithm(s) x {len(exp.seed_indices)} seed(s) = {len(exp.cells())} runs, budget {exp.budget}, "
                f"pop {exp.pop if exp.pop is not None else 'per algorithm'} -> {exp.directory}",
                file=sys.stderr,
            )
        with stop_on_sigterm():
            results = run_experiment(
                exp, jobs=args.jobs, scheduler=scheduler, progress=not args.quiet
            )
    except KeyboardInterrupt:
        return EXIT_SIGINT
    except NoWorkers as exc:
        print(f"bench: error: {exc}", file=sys.stderr)
        return 1
    except Interrupted as exc:
        return 128 + exc.signum
    finally:
        if scheduler is not None:
            scheduler.close()
    s = results.campaign
    assert s is not None
    print(
        f"{s.ran} run(s) done ({s.errors} error(s)), {s.skipped_done} already stored, "
        f"{s.skipped_busy} in progress elsewhere; {s.seconds:.1f} s; store: {exp.directory}"
    )
    builds = s.builds.line()
    if builds is not None:
        print(builds)
    _closing(results, exp, args)
    return EXIT_RUN_ERRORS if s.errors else EXIT_OK


def _closing(results: Any, exp: Any, args: argparse.Namespace) -> None:
    """The end of ``bench run``: the median hypervolumes, the failures, the next command."""
    from .. import reporting

    where = f"--name {exp.name}" + (f" --out {args.out}" if args.out else "")
    try:
        lines = reporting.closing_lines(results, where)
    except ValueError as exc:  # e.g. no reference set for a problem: the runs are stored
        lines = [f"hv: not summarised here ({exc})", f"next: bench report {where}"]
    print("\n".join(lines))


def _warn_broken_plugins() -> None:
    from .. import plugins

    for line in plugins.broken():
        print(f"bench: warning: {line}", file=sys.stderr)


def _add_skip_damaged(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--skip-damaged",
        action="store_true",
        help="leave out runs that fail their integrity checks (and say so) instead of refusing",
    )


def _note_skipped(results: Any) -> None:
    if results.damaged:
        print(
            f"note: {len(results.damaged)} damaged run(s) left out of every table and figure "
            "(and of the union reference sets): "
            + ", ".join(c.key for c in results.damaged)
            + "; `bench verify --repair` quarantines them for the next `bench run`",
            file=sys.stderr,
        )


def _configure_report(p: argparse.ArgumentParser) -> None:
    add_store_options(p, "default")
    p.add_argument(
        "--format",
        choices=["table", "csv", "markdown", "latex", "paper-latex", "paper-markdown", "ranking"],
        default="table",
        help="table (default), csv (the tidy table), markdown or latex (the summary), or "
        "paper-latex / paper-markdown: per indicator, problems × optimisers, median (IQR), "
        "best bold, second underlined, † where the difference to the best is significant; "
        "ranking: Friedman mean ranks across the problems, pairwise Wilcoxon-Holm",
    )
    _add_skip_damaged(p)
    add_reference_option(p)
    p.add_argument(
        "--suite-tables",
        action="store_true",
        help="also write report/suite/: the area under the runtime ECDF with its bootstrap "
        "interval (whole experiment and per group), ERT at selected hypervolume-gap targets, "
        "the gap at fixed budgets and feasibility at budgets, as CSV, Markdown and LaTeX "
        "(docs/runtimes.md)",
    )
    p.add_argument(
        "--html",
        action="store_true",
        help="also write report/report.html: one self-contained page that opens offline "
        "from the file system: the verdict first (ranking and CD diagram, runtime ECDF, the "
        "best per problem), contents, per problem its comparison table beside its figures, "
        "then the full-precision tables, configuration and versions (folded)",
    )


def _report(args: argparse.Namespace) -> int:
    from .. import indicators, reporting
    from ..analysis.report import render
    from ..api import open_results

    with usage_errors():
        results = open_results(
            args.out, args.name, skip_damaged=args.skip_damaged, **reference_arguments(args)
        )
    _note_skipped(results)
    summary = results.summary()
    text = None
    if args.format != "csv":
        with usage_errors():  # e.g. a ranking of one problem: refused before anything is written
            text = render(summary, args.format)
    try:
        where = reporting.write_report(results)
    except OSError as exc:
        raise UsageError(
            f"cannot write the report under {str(results.directory)!r}: {exc.strerror}"
        ) from None
    if args.suite_tables:
        with usage_errors():
            tables = reporting.write_suite_tables(results)
        print(f"suite tables: {tables[0].parent} ({len(tables)} files)", file=sys.stderr)
    if args.html:
        page = reporting.write_page(results)
        print(f"page: {page}", file=sys.stderr)
    if args.format == "csv":
        sys.stdout.write(results.tidy().to_csv(index=False))
        return EXIT_OK
    print(text)
    refs = results.reference_sets()
    kinds = ", ".join(f"{k}: {r.name} ({len(r.points)} points)" for k, r in sorted(refs.items()))
    print(f"\nreference sets: {kinds}; tables in {where}", file=sys.stderr)
    loose = [n for n in indicators.names() if not indicators.describe(n).pareto_compliant]
    if loose:
        print(f"note: {', '.join(loose)} not Pareto compliant", file=sys.stderr)
    failed = len(results.failed)
    if failed:
        print(
            f"note: {failed} run(s) raised; they count as the worst value in every statistic "
            f"(n_failed) and are retried by the next `bench run` (tracebacks in "
            f"{results.directory / 'runs'}/*.error.json)",
            file=sys.stderr,
        )
    undefined = summary[summary.n_undefined > 0]
    if len(undefined):
        print(
            "note: undefined or infinite values (e.g. no feasible point, a one-point front) count "
            "as the worst value in every statistic; see the n_undefined column",
            file=sys.stderr,
        )
    return EXIT_OK


#: the experiment-level figures ``bench plot`` draws besides the figure table's
SUITE_FIGURES = ("ecdf", "feasibility", "cd")


def _configure_plot(p: argparse.ArgumentParser) -> None:
    from .. import figures  # the table (light: no matplotlib) names the figures and picks

    add_store_options(p, "default")
    p.add_argument(
        "--runs",
        choices=["best", "all"],
        default="best",
        help="fronts of the best-median run (default) or all runs",
    )
    p.add_argument(
        "--pick",
        action="append",
        choices=figures.PICKS,
        help=f"solutions to decode (default {', '.join(figures.DEFAULT_PICKS)})",
    )
    p.add_argument(
        "--figure",
        action="append",
        metavar="NAME",
        help="draw only this figure of the figure table (repeatable; default: every figure "
        f"that applies: {', '.join(figures.names())}, and any a plug-in registers with "
        "benchmark.figures.register), or of the experiment-level figures: "
        f"{', '.join(SUITE_FIGURES)} (runtime ECDFs, feasibility curves, CD diagram)",
    )
    _add_skip_damaged(p)
    add_reference_option(p)


def _plot(args: argparse.Namespace) -> int:
    from .. import reporting
    from ..api import open_results
    from ..figures.table import DEFAULT_PICKS, select_for

    with usage_errors():
        results = open_results(
            args.out, args.name, skip_damaged=args.skip_damaged, **reference_arguments(args)
        )
    _note_skipped(results)
    # the experiment-level figures (ECDF, feasibility, CD diagram) are not per problem
    wanted = args.figure
    suite = None if wanted is None else [f for f in wanted if f in SUITE_FIGURES]
    per_problem = None if wanted is None else [f for f in wanted if f not in SUITE_FIGURES]
    paths = []
    if per_problem is None or per_problem:
        with usage_errors():  # an unknown --figure: the message lists the registered names
            chosen = (
                None if per_problem is None else [e.name for e in select_for(results, per_problem)]
            )
        picks = tuple(args.pick or DEFAULT_PICKS)
        paths += reporting.save_plots(results, args.runs, picks, figures=chosen)
    if suite is None or suite:
        not_drawn: list[str] = []
        paths += reporting.save_suite_plots(results, suite, not_drawn)
        for line in not_drawn:  # asked for by --figure: say why there is no file
            print(f"note: not drawn: {line}", file=sys.stderr)
    for path in paths:
        if path.suffix == ".png":
            print(path)
    return EXIT_OK


def _configure_verify(p: argparse.ArgumentParser) -> None:
    add_store_options(p, "default")
    p.add_argument(
        "--repair",
        action="store_true",
        help="move each damaged run to the store's quarantine/ folder (never deleted) so the "
        "next `bench run` computes it again; remove stale temporary folders",
    )


def _verify(args: argparse.Namespace) -> int:
    from ..paths import results_dir
    from ..store import RunStore

    root = (Path(args.out) if args.out else results_dir()) / args.name
    store = RunStore(root)
    if not store.runs.is_dir():
        raise UsageError(f"no run store under {str(root)!r}; check --out/--name")
    keys = sorted(p.name for p in store.runs.iterdir() if p.is_dir() and not p.name.startswith("."))
    checks = [store.check(k) for k in keys]
    damaged = [c for c in checks if c.damaged]
    unverified = [c for c in checks if c.status == "unverified"]
    for c in damaged:
        print(f"damaged     {c.line()}")
    for c in unverified:
        print(f"unverified  {c.line()} (written before checksums existed)")
    stale = store.stale_temporaries()
    for tmp in stale:
        print(f"stale       {tmp} (a killed run's temporary folder)")
    if args.repair:
        for c in damaged:
            print(f"quarantined {c.key} -> {store.quarantine(c.key)}")
        for tmp in stale:
            shutil.rmtree(tmp, ignore_errors=True)
            print(f"removed     {tmp}")
    ok = len(checks) - len(damaged) - len(unverified)
    print(
        f"{len(checks)} run(s) checked under {root}: {ok} ok, {len(unverified)} unverified, "
        f"{len(damaged)} damaged{' (quarantined)' if args.repair and damaged else ''}; "
        f"{len(stale)} stale temporary folder(s){' (removed)' if args.repair and stale else ''}"
    )
    return EXIT_RUN_ERRORS if damaged else EXIT_OK


def _configure_list(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "-v", "--verbose", action="store_true", help="also list every option with its default"
    )


def _list(args: argparse.Namespace) -> int:
    import dataclasses

    from .. import plugins

    # -v prints an entry's own fields, so a fact added to an entry type is listed unasked;
    # name, description and origin are on the heading line, the callable is not a fact
    heading = {"name", "description", "origin"}
    for kind in plugins.KINDS:
        print(f"{kind}:")
        if kind == "suites":
            _list_suites(plugins.entries(kind), args.verbose)
            continue
        for name, entry in plugins.entries(kind).items():
            print(f"  {name:14s} {entry.description}  [{entry.origin}]")
            if not args.verbose:
                continue
            values = {f.name: getattr(entry, f.name) for f in dataclasses.fields(entry)}
            options = values.pop("options", {})
            execution = values.pop("execution_options", frozenset())
            reference = values.pop("reference", None)
            if reference is not None:
                # an array-native entry names the pymoo flow its runs are tested to equal
                print("      implementation: native (arrays); reference: pymoo's flow, equal runs")
            for field, value in values.items():
                if field in heading or callable(value) or value in ((), frozenset()):
                    continue
                if isinstance(value, frozenset | tuple):
                    value = ", ".join(sorted(value) if isinstance(value, frozenset) else value)
                print(f"      {field}: {value}")
            for opt, default in options.items():
                only = "  (execution only)" if opt in execution else ""
                print(f"      {opt} = {default!r}{only}")
    _list_arms()
    for line in plugins.broken():
        print(f"broken plug-in: {line}")
    return EXIT_OK


def _list_arms() -> None:
    """One line per registered arm (``bench arm list`` builds them: joints, capsules, hash)."""
    from problems.robot import registry

    print("arms (bench arm list: joints, capsules, source):")
    for name in registry.names():
        entry = registry.describe(name)
        print(f"  {name:14s} {entry.description}  [{entry.origin}]")


def _list_suites(entries: Any, verbose: bool) -> None:
    """One line per suite with its size; with ``verbose`` every member (label, problem and
    options). A suite whose members cannot be read says why on its line."""
    import problems

    for name, entry in entries.items():
        try:
            members = problems.suite_members(name)
        except ValueError as exc:
            print(f"  {name:14s} (members unreadable: {exc})  [{entry.origin}]")
            continue
        size = f"{len(members)} problem{'s' if len(members) != 1 else ''}"
        print(f"  {name:14s} {size}: {entry.description}  [{entry.origin}]")
        if verbose:
            for m in members:
                options = ", ".join(f"{k}={v!r}" for k, v in m.options.items())
                shown = m.problem + (f"[{options}]" if options else "")
                print(f"      {m.label}" + ("" if shown == m.label else f" = {shown}"))


def _pick(text: str) -> str:
    from ..analysis.picks import check_pick

    try:
        check_pick(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _configure_trajectory(p: argparse.ArgumentParser) -> None:
    from ..trajectory_files import ANIMATIONS

    add_store_options(p, "default")
    p.add_argument("--problem", help="problem label (required when the experiment has several)")
    p.add_argument(
        "--algo", help="algorithm label (default: the best by median hypervolume on the problem)"
    )
    p.add_argument("--seed", type=int, help="seed index (default: the best-median run)")
    p.add_argument(
        "--pick",
        type=_pick,
        default="knee",
        help="the solution: knee (default), min-f1, min-f2, min-f3, or row N of the run's front",
    )
    p.add_argument(
        "--rate",
        type=positive_float,
        metavar="HZ",
        help="resample at HZ samples per second (default: the rollout's own grid)",
    )
    p.add_argument(
        "--to",
        metavar="DIR",
        help="folder of the files (default OUT/NAME/trajectory/PROBLEM/ALGO-seedK-PICK)",
    )
    p.add_argument(
        "--animation",
        choices=ANIMATIONS,
        default="gif",
        help="the arm moving through the scene: gif (default), mp4 (needs ffmpeg) or none",
    )
    p.add_argument(
        "--frames", type=positive_int, default=60, help="frames of the animation (default 60)"
    )
    add_reference_option(p)


def _trajectory(args: argparse.Namespace) -> int:
    from ..api import open_results
    from ..trajectory_files import write_trajectory

    if args.frames < 2:
        raise UsageError(f"--frames {args.frames}: an animation needs at least 2 frames")
    if args.to is not None and Path(args.to).exists() and not Path(args.to).is_dir():
        raise UsageError(f"--to {args.to!r} is a file; give a folder")
    with usage_errors():
        results = open_results(args.out, args.name, **reference_arguments(args))
        done = write_trajectory(
            results,
            args.problem,
            args.algo,
            seed=args.seed,
            pick=args.pick,
            rate=args.rate,
            to=args.to,
            animation=args.animation,
            frames=args.frames,
        )
    state = "feasible" if done.feasible else "INFEASIBLE (the limits are not all met)"
    print(
        f"{done.problem}: {done.algorithm} seed {done.seed}, {done.pick} solution ({state}), "
        f"{done.samples} samples, run {done.key}"
    )
    for path in done.paths:
        print(path)
    return EXIT_OK


COMMANDS = (
    Command(
        "run",
        "run an experiment: problems x algorithms x seeds, stored under results/",
        "Run every (problem, algorithm, seed) cell at one evaluation budget and store each run "
        "under OUT/NAME/runs/. Finished runs are skipped, so re-running the same command after a "
        "crash completes the experiment. --suite NAME runs every member of a suite as a problem "
        "(`bench list` shows the suites). Defaults: problem paper (none with --suite), "
        f"algorithm mopso, {DEFAULT_SEEDS} seeds, "
        f"budget {DEFAULT_BUDGET} evaluations, each algorithm's default population (100 for most). "
        "A name may be an "
        "import path module:callable (the current folder is on the path).",
        _configure_run,
        _run,
    ),
    Command(
        "report",
        "indicators and statistics from the stored fronts",
        "Compute every registered indicator (hv, rel_hv, gspread, igd_plus, and plug-ins) for "
        "every stored run of an experiment (normalised by the reference set's ideal and nadir: "
        "the problem's fixed reference set, else its analytic front, else the experiment union; "
        "docs/references.md), and a summary with median, "
        "IQR, mean, std, Holm-corrected Wilcoxon rank-sum p-values and Vargha-Delaney A12 against "
        "the best algorithm, and Friedman average ranks; undefined values count as the worst. "
        "Tables and the reference sets are written to OUT/NAME/report/.",
        _configure_report,
        _report,
    ),
    Command(
        "plot",
        "figures from the stored runs (fronts, anytime curves, box plots, trajectories)",
        "Draw, from the run store only, every figure of the figure table that applies to each "
        "problem (benchmark.figures: Pareto fronts, anytime hypervolume and minimum-objective "
        "curves, indicator box plots, attainment functions and, for problems tagged robot, the "
        "trajectory and arm snapshots of chosen solutions), as PNG and PDF under "
        "OUT/NAME/plots/; --figure NAME draws only those.",
        _configure_plot,
        _plot,
    ),
    Command(
        "trajectory",
        "the joint trajectory of a chosen solution: CSV, ROS JointTrajectory JSON, animation",
        "Decode one solution of a robot problem (default: the knee of the best-median run of "
        "the best algorithm by median hypervolume) with the problem's own rollout and write "
        "trajectory.csv (t, q, qd, qdd, tau per joint, d_min), trajectory.json (the layout of "
        "trajectory_msgs/JointTrajectory), solution.json (which run and solution, F, G) and an "
        "animation of the arm moving through the scene, into "
        "OUT/NAME/trajectory/PROBLEM/ALGO-seedK-PICK/ or --to DIR.",
        _configure_trajectory,
        _trajectory,
    ),
    Command(
        "list",
        "show the registered problems, algorithms, indicators and suites, with their origin",
        "List every registered problem, algorithm, indicator and suite (built-in or from a "
        "plug-in, with the distribution and version; suites with their size, and with -v their "
        "members), and any plug-in that failed to load.",
        _configure_list,
        _list,
    ),
    Command(
        "verify",
        "check every stored run: checksums, configuration, fronts, counts",
        "Check every run of an experiment's store: the record parses and hashes to its "
        "checksum, the configuration hashes to the run's key, every listed file is present with "
        "its size and SHA-256, the fronts load and are non-dominated and feasible, the counts "
        "agree with the files. One line per problem found, then a summary; exit 0 when clean, 1 "
        "when damage was found. Runs written before checksums existed are reported as "
        "unverified. --repair moves damaged runs to quarantine/ so the next `bench run` "
        "computes them again.",
        _configure_verify,
        _verify,
    ),
)
