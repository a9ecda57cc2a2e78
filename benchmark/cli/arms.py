"""``bench arm list | check``: the registered arms, and any URDF checked against Pinocchio."""

from __future__ import annotations

import argparse

from ._common import EXIT_OK, EXIT_RUN_ERRORS, Command, UsageError, positive_int, usage_errors


def _configure(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    sub.add_parser(
        "list",
        help="every registered arm: joints, capsules, source hash",
        description="Build every registered arm (fitting capsules to its meshes, once per "
        "machine: the fits are cached) and print its joints, capsules and source.",
    )
    check = sub.add_parser(
        "check",
        help="load a URDF's chain and compare it with Pinocchio; the capsule fit table",
        description="Load the serial chain of PATH from --base (default the root link) to "
        "--tip, compare every joint frame, the tool frame, the tool Jacobian and the RNEA "
        "torques with Pinocchio's reading of the same file over random states, and print the "
        "capsules fitted to its collision meshes. Exit 0 when every figure is within 1e-9 of "
        "the vector's norm, 1 when one is not, 2 when the file cannot be represented (the "
        "message names the element).",
    )
    check.add_argument("path", metavar="PATH", help="the URDF file")
    check.add_argument("--tip", required=True, metavar="LINK", help="the tool link")
    check.add_argument("--base", metavar="LINK", help="the base link (default: the root link)")
    check.add_argument(
        "--collision",
        choices=("auto", "primitives", "fit"),
        default="auto",
        help="how collision geometry is read (default auto: fit when the file has meshes)",
    )
    check.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="a folder holding the packages of package:// mesh URIs (repeatable)",
    )
    check.add_argument(
        "--states", type=positive_int, default=50, help="random states compared (default 50)"
    )


def _handle(args: argparse.Namespace) -> int:
    if args.action == "list":
        from problems.robot import registry

        for name in registry.names():
            with usage_errors():
                facts = registry.summary(name)
            print(
                f"{name:26s} {facts['joints']} joints, {facts['capsules']:3d} capsules  "
                f"{facts['description']}"
            )
            print(f"{'':26s} {facts['source']}")
        return EXIT_OK
    from pathlib import Path

    from problems.robot.check import check_urdf

    if not Path(args.path).is_file():
        raise UsageError(f"{args.path!r} is not a file; give the path of a URDF")
    with usage_errors():
        found = check_urdf(
            args.path,
            args.tip,
            base=args.base,
            states=args.states,
            collision=args.collision,
            package_dirs=tuple(args.package_dir),
        )
    print("\n".join(found.lines()))
    return EXIT_OK if found.passed else EXIT_RUN_ERRORS


COMMANDS = (
    Command(
        "arm",
        "arms: list the registered ones; check any URDF against Pinocchio",
        "`list` prints every registered arm (the paper's and the serial arms of "
        "example-robot-data) with its joints, capsules and source hash; `check PATH --tip "
        "LINK` loads a URDF's chain as the robot problems would and compares its kinematics "
        "and dynamics with Pinocchio's, with the table of capsules fitted to its meshes.",
        _configure,
        _handle,
    ),
)
