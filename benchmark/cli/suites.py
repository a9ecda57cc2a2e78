"""``bench suite generate | show``: a frozen suite of trajectory-v1's families for any arm."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import EXIT_OK, Command, UsageError, positive_int, usage_errors


def _configure(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    gen = sub.add_parser(
        "generate",
        help="draw trajectory-v1's families for an arm into a suite file",
        description="Draw the four families of trajectory-v1 (sphere, cluster, bar, gap) at "
        "its three tiers for ARM — a cell file (its [arm] and [task]; its obstacles are left "
        "out) or a built-in arm with a nominal task (paper, panda) — measure the side the "
        "obstacles go on, accept each instance by the suite's checks, and write the frozen "
        "suite file FILE (never over an existing one). Run it with `bench run --suite-file "
        "FILE`.",
    )
    gen.add_argument("--arm", required=True, metavar="ARM", help="a cell file, or paper/panda")
    gen.add_argument("--name", required=True, metavar="NAME", help="the suite's name")
    gen.add_argument("--to", required=True, metavar="FILE", help="the suite file (.json)")
    gen.add_argument(
        "--per-tier",
        type=positive_int,
        default=2,
        metavar="K",
        help="instances per family and tier (default 2, as trajectory-v1: 24 instances)",
    )
    show = sub.add_parser(
        "show",
        help="verify a suite file and list its instances",
        description="Verify FILE (its hashes and its arm's source) and print its arm, the "
        "measured obstacle side and one line per instance.",
    )
    show.add_argument("file", metavar="FILE", help="a suite file of `bench suite generate`")


def _handle(args: argparse.Namespace) -> int:
    from problems.families import own

    if args.action == "show":
        with usage_errors():
            suite = own.read_suite_file(args.file)
        doc = suite.document
        side = doc["side"]
        print(
            f"{suite.name}: {len(suite.instances)} instances on arm {suite.arm.label} "
            f"({suite.arm.source or 'built in code'}), generated in "
            f"{doc['generation_seconds']:.0f} s"
        )
        print(
            f"obstacles {'above' if side['side_deg'] > 0 else 'below'} the path (the arm's "
            f"swept body reaches {side['extent_up_m']:.3f} m above it, "
            f"{side['extent_down_m']:.3f} m below)"
        )
        for ident, row in suite.instances.items():
            fig = row["figures"]
            print(
                f"  {ident:32s} free {fig['free_fraction']:6.1%}  feasible "
                f"{fig['feasible_fraction']:6.1%}  {fig['draws']} draw(s)"
            )
        return EXIT_OK
    to = Path(args.to)
    if not own.is_suite_file(str(to)):
        raise UsageError(f"--to {args.to!r}: a suite file's name ends in {own.SUFFIX}")
    if to.exists():
        raise UsageError(
            f"--to {args.to!r} exists; a suite is never overwritten: choose a new file"
        )
    if not args.name or "/" in args.name:
        raise UsageError(f"--name {args.name!r}: give a non-empty name without '/'")
    with usage_errors():
        own.check_per_tier(args.per_tier)
    from ..atomic import write_text

    try:
        text = own.generate(
            args.name,
            args.arm,
            to,
            per_tier=args.per_tier,
            progress=lambda m: print(m, file=sys.stderr, flush=True),
        )
    except (RuntimeError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    write_text(to, text)
    suite = own.read_suite_file(to)
    print(
        f"{to}: {len(suite.instances)} instances of {suite.name} on {suite.arm.label} in "
        f"{suite.document['generation_seconds']:.0f} s; run them with "
        f"`bench run --suite-file {to} --algo nsga2`"
    )
    return EXIT_OK


COMMANDS = (
    Command(
        "suite",
        "suites for any arm: generate trajectory-v1's families, show a suite file",
        "`generate --arm ARM --name NAME --to FILE` draws the families of trajectory-v1 for an "
        "arm into a frozen suite file that `bench run --suite-file FILE` runs; `show FILE` "
        "verifies one and lists its instances.",
        _configure,
        _handle,
    ),
)
