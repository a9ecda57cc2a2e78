"""The ``bench`` command line: a table of commands, each a parser and a handler side by side,
in groups by kind (:mod:`.experiments`: run, report, plot, list, verify; :mod:`.measure`:
perf, calibrate, scenes, overhead, validate; :mod:`.references`: reference; :mod:`.arms`:
arm; :mod:`.suites`: suite). Every handler
raises :class:`UsageError` (or the
configuration, plug-in and store errors) for bad input; :func:`main` prints it on one line
and exits 2.

The command line answers at once: this module and the command tables import only the standard
library and the light option declarations, each handler imports what its command needs when it
runs, and :func:`main` adds the arguments of the one command being run (``bench --help`` and
``bench list`` never build the other commands' parsers)."""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence

from . import arms, experiments, measure, references, suites
from ._common import EXIT_USAGE, Command, is_input_error

#: the commands by kind, in the order ``bench --help`` lists them
GROUPS: tuple[tuple[str, tuple[Command, ...]], ...] = (
    ("experiments", experiments.COMMANDS),
    ("measurements", measure.COMMANDS),
    ("reference sets", references.COMMANDS),
    ("arms", arms.COMMANDS),
    ("suites", suites.COMMANDS),
)
COMMANDS = tuple(cmd for _, group in GROUPS for cmd in group)

_EPILOG = """examples:
  bench run --algo mopso --seeds 10            the paper problem, 10 seeds, into results/default
  bench run --algo mopso,nsga2,moead --name cmp --jobs 2
  bench run --algo my_module:make_algo --problem zdt1 --name mine
  bench run --config experiment.toml --scheduler tcp://scheduler-host:8786
  bench report --name cmp --format markdown    indicators, statistics; tables in results/cmp/report
  bench report --name cmp --html               also one self-contained page, report/report.html
  bench plot --name cmp                        figures in results/cmp/plots
  bench list -v                                problems, algorithms, indicators, with origins
  bench reference show                         the fixed reference sets indicators normalise by

Runs are stored one per (problem, algorithm, seed) keyed by their resolved configuration;
re-running a command skips what is stored. Seeds: `bench run` uses indices 0..N-1 of the master
seed's SeedSequence; `bench validate` the reference protocol's pymoo seeds 1..N. Exit status: 0
success, 1 some runs raised (they are recorded), 2 bad input (nothing written). Run
`bench COMMAND -h` for each command."""


class _Parser(argparse.ArgumentParser):
    """argparse with our exit status 2 and a one-line error for bad input."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"bench: error: {message}\n")


_DESCRIPTION = (
    "trajbench: compare multi-objective optimisers on obstacle-avoiding trajectory\n"
    "planning for a 7-DOF arm (Liu et al., Mech. Sci. 13, 2022) and on ZDT/DTLZ."
)


def _grouped(groups: Sequence[tuple[str, Sequence[Command]]]) -> str:
    """The commands listed under their kind, one line each (``bench --help``)."""
    width = max(len(cmd.name) for _, group in groups for cmd in group) + 2
    lines = []
    for kind, group in groups:
        lines += ["", f"{kind}:"] + [f"  {cmd.name:{width}s}{cmd.help}" for cmd in group]
    return "\n".join(lines)


def build_parser(
    only: str | None = None,
    groups: Sequence[tuple[str, Sequence[Command]]] = GROUPS,
    prog: str = "bench",
) -> argparse.ArgumentParser:
    """The parser of ``groups``' commands; with ``only``, the other commands are listed (for
    ``--help`` and the "invalid choice" error) but their arguments are not added."""
    epilog = _EPILOG if groups is GROUPS else None
    parser = _Parser(
        prog=prog,
        usage=f"{prog} [-h] COMMAND ...",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(_DESCRIPTION if groups is GROUPS else "") + "\n" + _grouped(groups),
        epilog=epilog,
    )
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=_Parser, help=argparse.SUPPRESS
    )
    for _, group in groups:
        for cmd in group:
            p = sub.add_parser(cmd.name, description=cmd.description)
            if only is None or cmd.name == only:
                cmd.configure(p)
            p.set_defaults(handler=cmd.handler)
    return parser


def _one_line_warning(
    message: Warning | str, category: type[Warning], *args: object, **kwargs: object
) -> str:
    return f"bench: warning: {message}\n"


def _command_name(argv: Sequence[str]) -> str:
    """The command word of ``argv`` (the top-level parser has no option taking a value, so it
    is the first word that is not an option); ``""`` when there is none."""
    return next((word for word in argv if not word.startswith("-")), "")


def main(
    argv: Sequence[str] | None = None,
    commands: Sequence[tuple[str, Sequence[Command]]] = GROUPS,
    prog: str = "bench",
) -> int:
    """Run one command of ``commands`` (by kind; ``bench``'s own by default) on ``argv``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(only=_command_name(argv), groups=commands, prog=prog)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_USAGE
    formatter, warnings.formatwarning = warnings.formatwarning, _one_line_warning
    try:
        return int(args.handler(args))
    except BrokenPipeError:  # `bench list | head`: the reader is gone, which is not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:
        if not is_input_error(exc):
            raise
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        warnings.formatwarning = formatter


if __name__ == "__main__":
    sys.exit(main())
