"""``python -m problems.families [SUITE] [--out FILE]``: regenerate a suite's data file (for a
new version; v1's file is frozen and its hash pinned in :mod:`.suite`)."""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path

from .suite import SUITE_FILES, generate


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m problems.families")
    p.add_argument("suite", nargs="?", default="trajectory-v1", choices=list(SUITE_FILES))
    p.add_argument("--out", required=True, help="file to write (never the package's own)")
    args = p.parse_args(argv)
    text = generate(args.suite, progress=lambda m: print(m, file=sys.stderr, flush=True))
    Path(args.out).write_text(text)
    print(f"{args.out}: SHA-256 {hashlib.sha256(text.encode()).hexdigest()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
