"""``python -m studies COMMAND``: our published studies, run from a checkout's root.

The commands are :class:`benchmark.cli.Command` records, as ``bench``'s own are, and run through
the same ``main`` (one-line errors, exit status 2 for bad input): ``reproduce`` (the paper's
study, into docs/reproduction.md), ``convergence`` (the grid study behind the default number of
steps), ``report-speed`` (the suite-level report, timed from cold), ``overhead-paper`` and
``against-pymoo`` (the harness's own cost, :mod:`studies.overhead`) and ``perf`` (``bench perf``
with the tests' independent NumPy rollout as a further baseline). The comparison, the suite
study, the sensitivity and the tuning tables are modules run as ``python -m studies.NAME``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from benchmark.cli._common import (
    EXIT_OK,
    Command,
    UsageError,
    add_declared_options,
    add_store_options,
    check_writable_file,
    declared_flag,
    declared_values,
    positive_int,
    usage_errors,
)
from benchmark.cli.measure import configure_perf, run_perf
from studies.reproduction_config import ReproductionConfig


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _configure_convergence(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problem", default="paper", help="robot problem (default paper)")
    p.add_argument(
        "--grids", default="100,200,400,800", help="comma list of N (default 100,200,400,800)"
    )
    p.add_argument("--samples", type=positive_int, default=300, help="random ξ (default 300)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")


def _convergence(args: argparse.Namespace) -> int:
    from studies.convergence import convergence

    try:
        grids = tuple(int(v) for v in args.grids.split(","))
    except ValueError:
        raise UsageError(f"--grids {args.grids!r} must be a comma list of integers") from None
    print(f"{args.problem}: {args.samples} uniform ξ (seed {args.seed}), each grid vs 10x finer")
    with usage_errors():
        for row in convergence(args.problem, grids=grids, n=args.samples, seed=args.seed):
            print(row.line())
    return EXIT_OK


def _int_list(text: str) -> tuple[int, ...]:
    """``"100,1000"`` -> ``(100, 1000)``."""
    try:
        return tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give integers like 100,1000") from None


def _configure_reproduce(p: argparse.ArgumentParser) -> None:
    add_store_options(p, "reproduction")
    # the study's options, as declared in studies/reproduction_config.py
    add_declared_options(p, ReproductionConfig, with_defaults=True, nsga2_pops={"type": _int_list})
    p.add_argument(
        "--docs",
        metavar="DIR",
        help="where reproduction.md and its figures go (default: the project's docs/)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")


def _command_line(config: ReproductionConfig) -> str:
    """``python -m studies reproduce`` with the flags whose values differ from the declared defaults."""
    words = ["python -m studies reproduce"]
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if f.metadata.get("cli", True) and f.name != "jobs" and value != f.default:
            text = ",".join(map(str, value)) if isinstance(value, tuple) else str(value)
            words.append(f"{declared_flag(f)} {text}")
    return " ".join(words)


def _reproduce(args: argparse.Namespace) -> int:
    from benchmark.paths import docs_dir, results_dir
    from studies.reproduction import reproduce, write

    with usage_errors():
        values: dict[str, Any] = declared_values(args, ReproductionConfig)
        values["out"] = Path(args.out) if args.out else results_dir()
        config = ReproductionConfig(**values)
        docs = Path(args.docs) if args.docs is not None else docs_dir()
    try:
        docs.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--docs {str(docs)!r} cannot be created ({exc.strerror})") from None
    check_writable_file(str(docs / "reproduction.md"), "--docs")
    config = dataclasses.replace(config, docs=docs)
    with usage_errors():
        rep = reproduce(config, None if args.quiet else _progress)
    page = write(rep, _command_line(config))
    for claim in rep.claims:
        print(f"{claim.verdict:>22s}  {claim.claim}")
    print(f"\n{page} written in {rep.seconds:.0f} s (figures in {page.parent / 'reproduction'})")
    return EXIT_OK


def _configure_report_speed(p: argparse.ArgumentParser) -> None:
    add_store_options(p, "default")


def _report_speed(args: argparse.Namespace) -> int:
    from benchmark.paths import results_dir
    from studies import report_speed

    out = Path(args.out) if args.out is not None else results_dir()
    with usage_errors():
        result = report_speed.measure(out / args.name)
    print("\n".join(result.lines()))
    return EXIT_OK


def _configure_overhead_paper(p: argparse.ArgumentParser) -> None:
    p.add_argument("--problem", default="paper", help="robot problem (default paper)")
    p.add_argument(
        "--iterations",
        type=positive_int,
        default=20,
        help="iterations after the initial swarm (default 20)",
    )
    p.add_argument("--seed", type=int, default=0, help="the campaign's seed index (default 0)")


def _overhead_paper(args: argparse.Namespace) -> int:
    from studies import overhead

    with usage_errors():
        report = overhead.measure(args.problem, args.iterations, args.seed)
    print("\n".join(report.lines()))
    return EXIT_OK


def _configure_against_pymoo(p: argparse.ArgumentParser) -> None:
    from benchmark.experiments.options import DEFAULT_BUDGET
    from benchmark.measure.overhead import DEFAULT_CHECKPOINTS

    p.add_argument("--algo", required=True, metavar="NAME", help="the algorithm (one name)")
    p.add_argument("--problem", default="zdt1", help="problem (default zdt1)")
    p.add_argument("--seeds", type=positive_int, default=10, help="seeds (default 10)")
    p.add_argument("--pop", type=positive_int, help="pop_size (default the entry's, or 100)")
    p.add_argument(
        "--budget",
        type=positive_int,
        default=DEFAULT_BUDGET,
        help=f"evaluations per run (default {DEFAULT_BUDGET})",
    )
    p.add_argument(
        "--checkpoints",
        type=positive_int,
        default=DEFAULT_CHECKPOINTS,
        help=f"archive snapshots per run (default {DEFAULT_CHECKPOINTS}, as bench run)",
    )


def _against_pymoo(args: argparse.Namespace) -> int:
    from benchmark.measure.overhead import algorithm_names
    from studies import overhead

    with usage_errors():
        names = algorithm_names(args.algo)
        if len(names) != 1:
            raise UsageError(f"--algo {args.algo!r} names {len(names)} algorithms; give one")
        report = overhead.against_pymoo(
            names[0],
            args.problem,
            seeds=args.seeds,
            pop=args.pop,
            budget=args.budget,
            checkpoints=args.checkpoints,
            progress=_progress,
        )
    print("\n".join(report.lines()))
    return EXIT_OK


def _perf(args: argparse.Namespace) -> int:
    from tests.numpy_rollout import numpy_rollout

    return run_perf(args, numpy_rollout)


COMMANDS = (
    Command(
        "reproduce",
        "reproduce the paper's study: Figs. 6-12, Table 2, its claims, and NSGA-II",
        "Run (or reuse from the store) the paper's MOPSO study on `paper` (n_P = 1000, n_R = "
        "1500, c1 = c2 = 2.05, 101,000 evaluations, 10 seeds, a checkpoint after every flight) "
        "and NSGA-II at the same budget, and write docs/reproduction.md with the paper's "
        "figures, Table 2 beside ours, a claims table with bootstrap intervals and verdicts, "
        "and the comparison of the optimisers. Smaller --budget/--seeds make a quick check.",
        _configure_reproduce,
        _reproduce,
    ),
    Command(
        "convergence",
        "grid-convergence study that justifies the default number of steps (docs/spec.md §4)",
        "For each grid N, the share of random ξ whose f1, f3 are within 1%% and f2 within 2%% of "
        "the grid 10x finer, and how many feasibility verdicts change.",
        _configure_convergence,
        _convergence,
    ),
    Command(
        "report-speed",
        "time every suite-level table and figure of a stored experiment, from cold",
        "Open the stored experiment, compute every run's runtimes from its archive log, write "
        "the suite-level tables (report/suite) and figures (plots/: ECDFs, feasibility, CD "
        "diagram), timing each stage in one process (docs/runtimes.md).",
        _configure_report_speed,
        _report_speed,
    ),
    Command(
        "overhead-paper",
        "mopso-paper's own time per iteration and its repository's worst case",
        "Time mopso-paper (n_P = 1000, n_R = 1500) per iteration on a robot problem through "
        "the experiments' executor, split into the swarm's evaluation and everything else, "
        "and the repository's worst case: 1500 members and 1000 mutually non-dominated "
        "candidates, and leader selection for 1000 particles.",
        _configure_overhead_paper,
        _overhead_paper,
    ),
    Command(
        "against-pymoo",
        "one algorithm run by pymoo's own loop and as bench run runs it, seed by seed",
        "For each seed, the reference flow of the algorithm under pymoo's minimize on the "
        "bare problem (no archive), then the campaign's cell (problem set-up, the registry's "
        "implementation, the archive and its checkpoints), alternately after one warm-up "
        "each; the sums and the speed-up.",
        _configure_against_pymoo,
        _against_pymoo,
    ),
    Command(
        "perf",
        "bench perf, and the tests' NumPy rollout as a further baseline",
        "As `bench perf`, with the rollouts per second of the tests' independent NumPy "
        "implementation vectorised over the population beside the compiled paths, and its "
        "agreement with them.",
        lambda p: configure_perf(p, numpy_baseline=True),
        _perf,
    ),
)


def main(argv: list[str] | None = None) -> int:
    """``python -m studies`` on ``argv`` (the process's arguments by default)."""
    from benchmark.cli.app import main as run

    return run(argv, commands=(("studies", COMMANDS),), prog="python -m studies")
