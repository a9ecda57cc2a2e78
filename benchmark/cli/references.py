"""``bench reference build | analytic | show | check``: the fixed reference collections
(docs/references.md), and the ``--reference`` option of ``bench report``."""

from __future__ import annotations

import argparse
import gzip
import hashlib
import re
import sys
from pathlib import Path
from typing import Any

from .. import atomic
from ._common import EXIT_OK, EXIT_RUN_ERRORS, Command, UsageError, check_writable_file

#: a collection's name: lower case, digits, dots, dashes (it is a file name and a table label)
_NAME = re.compile(r"^[a-z0-9][a-z0-9._-]{0,63}$")


def add_reference_option(p: argparse.ArgumentParser) -> None:
    """``--reference auto|union`` and ``--references FILE`` (repeatable), for ``bench report``
    and ``bench plot``; read them with :func:`reference_arguments`."""
    p.add_argument(
        "--reference",
        choices=["auto", "union"],
        default="auto",
        help="normalisation: auto (default: the fixed reference of the problem's identity, "
        "else its analytic front, else the experiment union) or union (the experiment union "
        "everywhere, named so in every table)",
    )
    p.add_argument(
        "--references",
        action="append",
        default=[],
        metavar="FILE",
        help="an extra reference collection file, searched first (repeatable; also "
        "$TRAJBENCH_REFERENCES)",
    )


def reference_arguments(args: argparse.Namespace) -> dict[str, Any]:
    """The keywords of :class:`~benchmark.results.Results` that :func:`add_reference_option`'s
    flags give: ``reference`` and ``references``."""
    return {
        "reference": getattr(args, "reference", "auto"),
        "references": tuple(getattr(args, "references", ())),
    }


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _configure(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    build = sub.add_parser(
        "build",
        help="a union collection from the stored runs of a reference campaign",
        description="Per problem identity of the experiment's stored runs, the non-dominated "
        "union of their feasible fronts, with the campaign (algorithms, budgets, seeds, run "
        "keys) read from the runs' records, written as one collection file.",
    )
    build.add_argument("--from", dest="source", action="append", required=True,
                       metavar="OUT/NAME",
                       help="an experiment folder whose runs join the union: the reference "
                       "campaign's, repeatable to add the published studies' runs (a run "
                       "stored in two of them counts once)")  # fmt: skip
    build.add_argument("--collection", required=True, metavar="NAME",
                       help="the collection's name, e.g. robot-v1 (its version in the name)")  # fmt: skip
    build.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        help="the collection file to write (gzip-compressed when it ends in .gz)",
    )
    build.add_argument("--version", type=int, default=1, help="the collection's version (1)")
    build.add_argument("--problem", action="append", default=[], metavar="NAME",
                       help="only the runs of this registry problem, repeatable (e.g. paper; "
                       "trajectory-v1 for the suite's instances); default every run")  # fmt: skip
    build.add_argument("--without-algo", action="append", default=[], metavar="LABEL",
                       help="leave out every run of this algorithm label, repeatable (for a "
                       "leave-one-out sensitivity; recorded in the file)")  # fmt: skip
    build.add_argument("--skip-damaged", action="store_true",
                       help="leave out damaged runs (and say so) instead of refusing")  # fmt: skip
    build.add_argument("--with", dest="joined", action="append", default=[], metavar="FILE",
                       help="a collection file whose sets join the union, per problem identity "
                       "(repeatable): the parts of a campaign made over several sittings; its "
                       "record is kept under 'joined'")  # fmt: skip
    build.add_argument("--complete-only", action="store_true",
                       help="only the problems whose every cell (each algorithm at each seed "
                       "index of the experiment) is stored or recorded as failed: a part of a "
                       "campaign still under way, each set final")  # fmt: skip
    analytic = sub.add_parser(
        "analytic",
        help="the sampled analytic fronts of every built-in suite member that has one",
        description="problem.pareto_front() of every built-in suite member whose registry entry "
        "has an analytic front, keyed by the problem identity an experiment records.",
    )
    analytic.add_argument("--out", required=True, metavar="FILE", help="the file to write")
    analytic.add_argument("--collection", default="analytic-v1", help="name (analytic-v1)")
    analytic.add_argument("--version", type=int, default=1, help="the collection's version (1)")
    for name, text in (
        ("show", "one line per problem of the collections: label, kind, points, hv, SHA-256"),
        ("check", "verify the package's collection files (and extra ones): pinned SHA-256, "
         "checksums, ideal/nadir/hv, analytic fronts recomputed (equal up to the last bits, "
         "which differ per CPU)"),
    ):  # fmt: skip
        q = sub.add_parser(name, help=text, description=text[0].upper() + text[1:] + ".")
        q.add_argument("--collection", help="only this collection (default: every one)")
        q.add_argument("--file", action="append", default=[], metavar="FILE",
                       help="also this collection file (repeatable; $TRAJBENCH_REFERENCES too)")  # fmt: skip


def _handle(args: argparse.Namespace) -> int:
    action: dict[str, Any] = {
        "build": _build,
        "analytic": _analytic,
        "show": _show,
        "check": _check,
    }
    return int(action[args.action](args))


def _check_name(name: str, version: int) -> None:
    if not _NAME.match(name):
        raise UsageError(
            f"--collection {name!r} is not allowed; use lower-case letters, digits, '.', '-' "
            "and '_' (e.g. robot-v1)"
        )
    if version < 1:
        raise UsageError(f"--version {version} must be >= 1")


def _write(path: str, name: str, version: int, made: dict[str, Any], entries: list[Any]) -> int:
    from ..analysis import references

    text = references.render(name, version, made, entries)
    data = text.encode()
    if path.endswith(".gz"):  # mtime 0: the same content gives the same bytes
        data = gzip.compress(data, compresslevel=9, mtime=0)
    atomic.write_bytes(path, data)
    for e in entries:
        print(_line(e["problem"], e["kind"], e["n_points"], e["hv"], e["sha256"]))
    digest = hashlib.sha256(data).hexdigest()
    print(f"{len(entries)} reference set(s) -> {path}; file SHA-256 {digest}", file=sys.stderr)
    print(
        f'to ship it: copy it to benchmark/references/ and pin it in PACKAGE_FILES: "{name}": '
        f'("{Path(path).name}", "{digest}")',
        file=sys.stderr,
    )
    return EXIT_OK


def _build(args: argparse.Namespace) -> int:
    from ..analysis.reference_build import campaign_record, union_entries

    _check_name(args.collection, args.version)
    check_writable_file(args.out, "--out")
    folders = [Path(f) for f in args.source]
    names = [f.name for f in folders]
    if len(set(names)) < len(names):
        raise UsageError(
            f"--from {' '.join(args.source)}: two experiments share a folder name; the file "
            "records them by name, so give each experiment its own"
        )
    from ..analysis import references

    try:
        runs, failed, damaged = _campaign_runs(folders, args)
        joined = [references.load_file(f) for f in args.joined]
        earlier = [e for c in joined for e in c.entries.values()]
        entries, left_out = union_entries(runs, earlier)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if damaged:
        print(f"note: {damaged} damaged run(s) left out", file=sys.stderr)
    made = campaign_record(runs, names, n_failed=failed, without=args.without_algo)
    made["left_out_without_a_feasible_point"] = left_out
    if joined:
        made["joined"] = [
            {"collection": c.name, "version": c.version, "file": Path(f).name, "made": c.made}
            for c, f in zip(joined, args.joined, strict=True)
        ]
    if left_out:
        print(
            f"note: {len(left_out)} problem(s) left out, no run found a feasible point (they "
            f"keep the experiment union): {', '.join(left_out)}",
            file=sys.stderr,
        )
    flags = "".join(f" --from {name}" for name in names)
    flags += "".join(f" --problem {name}" for name in args.problem)
    flags += "".join(f" --without-algo {label}" for label in args.without_algo)
    flags += " --complete-only" if args.complete_only else ""
    flags += "".join(f" --with {Path(f).name}" for f in args.joined)
    # folder names only: the file travels, the paths of the machine that made it do not
    made["command"] = (
        f"bench reference build{flags} --collection {args.collection} --out {Path(args.out).name}"
    )
    return _write(args.out, args.collection, args.version, made, entries)


def _campaign_runs(folders: list[Path], args: argparse.Namespace) -> tuple[list[Any], int, int]:
    """The selected runs of every experiment in ``folders`` (each run key once), how many
    selected cells failed and how many damaged runs were skipped; ``ValueError`` names what
    selected nothing."""
    from ..results import Results

    runs: dict[str, Any] = {}
    failed = damaged = 0
    labels: set[str] = set()
    for folder in folders:
        results = Results(folder, skip_damaged=args.skip_damaged).require_runs()
        damaged += len(results.damaged)
        chosen = [
            r for r in results.runs if not args.problem or r.config.problem.name in args.problem
        ]
        if args.complete_only:
            chosen = _complete(folder, chosen, results.failed)
            if not chosen:
                raise ValueError(
                    f"--complete-only: no problem of {folder.name} has all its cells yet"
                )
        if not chosen:
            stored = sorted({r.config.problem.name for r in results.runs})
            raise ValueError(
                f"--problem {', '.join(args.problem)}: no run of it under {str(folder)!r}; "
                f"its problems are {', '.join(stored)}"
            )
        labels.update(r.config.algorithm.label for r in chosen)
        for run in chosen:
            if run.config.algorithm.label not in args.without_algo:
                runs.setdefault(run.key, run)
        failed += sum(
            1
            for c in results.failed
            if (not args.problem or c.problem.name in args.problem)
            and c.algorithm.label not in args.without_algo
        )
    unknown = sorted(set(args.without_algo) - labels)
    if unknown:
        raise ValueError(
            f"--without-algo {', '.join(unknown)}: no selected run is by it; the runs' "
            f"algorithms are {', '.join(sorted(labels))}"
        )
    if not runs:
        raise ValueError("--without-algo leaves no run: there is no reference set to make")
    return list(runs.values()), failed, damaged


def _complete(folder: Path, runs: list[Any], failed: list[Any]) -> list[Any]:
    """The runs of the problems whose every cell of the experiment's grid (each algorithm at
    each seed index, from its experiment.json) is stored or has failed."""
    import json

    try:
        plan = json.loads((folder / "experiment.json").read_text())
        algorithms = len(plan["algorithms"])
        seeds = len(plan["seed_list"]) if plan.get("seed_list") else int(plan["seeds"])
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError(
            f"--complete-only: {str(folder / 'experiment.json')!r} does not say the experiment's "
            "algorithms and seeds; run its bench run command again to rewrite it"
        ) from None
    done: dict[str, int] = {}
    for config in [r.config for r in runs] + list(failed):
        done[config.problem.label] = done.get(config.problem.label, 0) + 1
    whole = {label for label, n in done.items() if n >= algorithms * seeds}
    print(
        f"note: --complete-only: {len(whole)} of {len(done)} problem(s) of {folder.name} have "
        f"all {algorithms * seeds} cells",
        file=sys.stderr,
    )
    return [r for r in runs if r.config.problem.label in whole]


def _analytic(args: argparse.Namespace) -> int:
    from ..analysis.reference_build import analytic_entries

    _check_name(args.collection, args.version)
    check_writable_file(args.out, "--out")
    entries, made = analytic_entries(progress=_progress)
    made["command"] = f"bench reference analytic --out {Path(args.out).name}"
    return _write(args.out, args.collection, args.version, made, entries)


def _line(problem: str, kind: str, n: int, hv: float, sha: str) -> str:
    return f"{problem:<44} {kind:<8} {n:>6} points  hv {hv:.6f}  sha256 {sha[:16]}"


def _selected(args: argparse.Namespace) -> list[Any]:
    from ..analysis import references

    found = references.collections(args.file)
    if args.collection is None:
        return found
    chosen = [c for c in found if c.name == args.collection]
    if not chosen:
        names = ", ".join(c.name for c in found)
        raise UsageError(f"--collection {args.collection!r}: no such collection; there are {names}")
    return chosen


def _show(args: argparse.Namespace) -> int:
    for coll in _selected(args):
        print(
            f"# {coll.name} (version {coll.version}, {len(coll.entries)} sets, "
            f"{coll.path}, SHA-256 {coll.file_sha256[:16]}…)"
        )
        from ..analysis.references import reference_hv

        for e in coll.entries.values():
            hv = reference_hv(e.points, e.ideal, e.nadir)  # under the current normalisation
            print(_line(e.problem, e.kind, len(e.points), hv, e.sha256))
    return EXIT_OK


def _check(args: argparse.Namespace) -> int:
    from ..analysis import references

    bad: list[str] = []
    try:
        chosen = _selected(args)
    except references.ReferenceFileError as exc:
        print(f"FAIL {exc}")
        return EXIT_RUN_ERRORS
    for coll in chosen:
        failed, notes = _recomputed(coll)
        found = references.check_collection(coll) + failed
        bad += found
        state = "ok" if not found else f"{len(found)} problem(s)"
        print(f"{coll.name}: {len(coll.entries)} reference sets, {state} ({coll.path})")
        for line in notes:
            print(f"note {line}")
    for line in bad:
        print(f"FAIL {line}")
    return EXIT_RUN_ERRORS if bad else EXIT_OK


def _recomputed(coll: Any) -> tuple[list[str], list[str]]:
    """The analytic entries whose points ``pareto_front()`` no longer gives (failures), and
    those it gives but for the last bits on this CPU (notes: the shipped points stay the
    reference; :mod:`~benchmark.analysis.last_bits`)."""
    import numpy as np

    import problems

    from ..analysis import last_bits

    failed, notes = [], []
    for e in coll.entries.values():
        if e.kind != "analytic" or "plugin" in e.identity:
            continue
        options = dict(e.identity["resolved"])
        front = problems.get_problem(str(e.identity["name"]), **options).pareto_front()
        if front is None:
            failed.append(f"{coll.name}: {e.problem}: the problem has no analytic front now")
            continue
        found = last_bits.compare(e.points, np.atleast_2d(front))
        if not found.same:
            failed.append(
                f"{coll.name}: {e.problem}: pareto_front() no longer gives these points "
                f"({found.describe()}; a changed problem or pymoo, or a damaged install)"
            )
        elif found.state == "last bits":
            notes.append(
                f"{coll.name}: {e.problem}: pareto_front() on this CPU {found.describe()}; "
                "NumPy's vectorised functions round per instruction set, so this is expected, "
                "and the shipped points stay the reference"
            )
    return failed, notes


COMMANDS = (
    Command(
        "reference",
        "fixed reference sets: build, analytic, show, check",
        "The fixed, versioned, checksummed reference sets indicators normalise by "
        "(docs/references.md). `build` makes a collection from a reference campaign's stored "
        "runs (non-dominated union per problem identity), `analytic` from the built-in suites' "
        "analytic fronts; `show` lists the collections' sets, `check` verifies the files.",
        _configure,
        _handle,
    ),
)
