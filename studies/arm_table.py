"""The table of docs/guide-own-arm.md: every registered URDF arm's capsules and its agreement
with Pinocchio, as ``bench arm check`` measures them.

    python -m studies.arm_table [--csv docs/data/arms/arms.csv] [--states 50]

One row per arm: joints, capsules, the collision elements fitted, their capsules' volume over
their convex hulls' (smallest and largest), the largest outward margin, and the largest
relative disagreement with Pinocchio over the joint frames, the tool frame, the Jacobian and
the RNEA torques.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from problems.robot import registry
from problems.robot.arms import example_robot_data_file
from problems.robot.check import check_urdf

HEADER = ["arm", "joints", "capsules", "fitted elements", "volume / hull", "largest margin (cm)",
          "worst disagreement with Pinocchio"]  # fmt: skip


def rows(states: int = 50) -> list[list[str]]:
    """The table's rows (strings as printed), one per URDF arm of the registry."""
    out = []
    for name in registry.names():
        entry = registry.describe(name)
        if not entry.urdf:
            continue
        found = check_urdf(
            example_robot_data_file(f"robots/{entry.urdf}"), entry.tip, states=states
        )
        fits = found.fits
        ratio = (
            f"{min(f.fit.ratio for f in fits):.2f}–{max(f.fit.ratio for f in fits):.2f}"
            if fits
            else "(primitives)"
        )
        margin = f"{100 * max(f.fit.margin for f in fits):.1f}" if fits else "–"
        out.append([
            name, str(found.robot.n_joints), str(len(found.robot.capsules)), str(len(fits)),
            ratio, margin, f"{max(found.errors.values()):.1e}",
        ])  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--csv", metavar="FILE", help="also write the table as printed")
    parser.add_argument("--states", type=int, default=50, help="random states per arm (50)")
    args = parser.parse_args(argv)
    table = [HEADER, *rows(args.states)]
    for row in table:
        print("| " + " | ".join(row) + " |")
    if args.csv:
        Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
        with open(args.csv, "w", newline="", encoding="utf-8") as fh:
            csv.writer(fh, lineterminator="\n").writerows(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
