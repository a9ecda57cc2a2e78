"""``python -m problems.families [SUITE] --out FILE``: draw a suite's data file from scratch
(for a new version, or to check that the generator still reproduces a frozen one: compare the
printed SHA-256 with the pinned one). Never writes the package's own file: a frozen version is
never edited. Bad input or an instance that exhausts its draw limit: one line, exit 2, nothing
written."""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

from .suite import SUITE_FILES, generate, suite_path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m problems.families")
    p.add_argument("suite", nargs="?", default="trajectory-v1", choices=list(SUITE_FILES))
    p.add_argument("--out", required=True, type=Path, help="file to write")
    args = p.parse_args(argv)
    out: Path = args.out
    if out.resolve() == suite_path(args.suite).resolve() or not out.parent.is_dir():
        print(
            f"python -m problems.families: error: --out {str(out)!r} is the frozen file or in "
            "no existing folder; write elsewhere and compare the SHA-256",
            file=sys.stderr,
        )
        return 2
    try:
        text = generate(args.suite, progress=lambda m: print(m, file=sys.stderr, flush=True))
    except (RuntimeError, ValueError) as exc:
        print(f"python -m problems.families: error: {exc}", file=sys.stderr)
        return 2
    out.write_text(text)
    print(f"{out}: SHA-256 {hashlib.sha256(text.encode()).hexdigest()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
