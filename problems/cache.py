"""Where trajbench keeps what it can make again: compiled libraries and capsule fits."""

from __future__ import annotations

import os
from pathlib import Path


def default_cache_dir() -> Path:
    """``$TRAJBENCH_CACHE_DIR``, else ``$XDG_CACHE_HOME/trajbench``, else ``~/.cache/trajbench``."""
    env = os.environ.get("TRAJBENCH_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "trajbench"
