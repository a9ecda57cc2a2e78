"""Shared set-up. Compiled rollouts go to a cache of this test session (removed at its end),
so tests never touch ~/.cache and never reuse a library another session built."""

from __future__ import annotations

import os
import shutil
import tempfile

import pytest

_CACHE = tempfile.mkdtemp(prefix="trajbench-test-cache-")
os.environ["TRAJBENCH_CACHE_DIR"] = _CACHE  # set at import: subprocesses of every test inherit it


def pytest_unconfigure(config: pytest.Config) -> None:
    shutil.rmtree(_CACHE, ignore_errors=True)
