"""The compiled-library cache: keyed, shared between processes, never half-written."""

from __future__ import annotations

import multiprocessing as mp
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from problems.planning.compiled import BatchEvaluator
from problems.planning.toolchain import (
    BUILD_PREFIX,
    CFLAGS,
    STAGED_SUFFIX,
    compile_function,
    compile_source,
    find_compiler,
)

#: what a cache holds once no build is running: per library, itself, its description, its lock
KEPT = re.compile(r"[^.][\w.-]*-[0-9a-f]{24}\.(so|json|lock)")


def leftovers(cache: Path) -> list[str]:
    """Everything in ``cache`` that a finished build should not have left there (its
    temporary build folder, a staged copy of the library, anything unexpected)."""
    return sorted(p.name for p in cache.iterdir() if not KEPT.fullmatch(p.name))


def tiny_function(scale: float) -> ca.Function:
    x = ca.SX.sym("x", 2)
    return ca.Function("tiny", [x], [scale * ca.sin(x) + ca.sumsqr(x)])


def _compile_in_child(args: tuple[str, float]) -> tuple[str, bool]:
    cache, scale = args
    lib = compile_function(tiny_function(scale), Path(cache))
    x = np.array([[0.3, -1.2]])
    value = BatchEvaluator(tiny_function(scale), "compiled", 1, Path(cache)).evaluate(x)[0]
    expected = scale * np.sin(x) + (x**2).sum()
    assert np.allclose(value, expected)
    return str(lib.path), lib.compiled_now


def test_cache_key_follows_the_function(tmp_path: Path) -> None:
    a = compile_function(tiny_function(1.0), tmp_path)
    b = compile_function(tiny_function(1.0), tmp_path)
    c = compile_function(tiny_function(2.0), tmp_path)
    assert a.compiled_now and not b.compiled_now and c.compiled_now
    assert a.path == b.path != c.path
    assert a.key != c.key


def test_concurrent_processes_share_one_library(tmp_path: Path) -> None:
    ctx = mp.get_context("spawn")
    with ctx.Pool(4) as pool:
        results = pool.map(_compile_in_child, [(str(tmp_path), 3.0)] * 4)
    paths = {p for p, _ in results}
    assert len(paths) == 1
    assert sum(now for _, now in results) == 1  # the lock made the others wait and reuse it
    assert leftovers(tmp_path) == []


def test_a_failed_build_leaves_nothing_and_a_leaked_one_would_be_seen(tmp_path: Path) -> None:
    compiler = find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")
    with pytest.raises(RuntimeError, match="compiling the CasADi rollout failed"):
        compile_source("broken", b"this is not C", compiler, CFLAGS, tmp_path)
    assert leftovers(tmp_path) == []
    (tmp_path / f"{BUILD_PREFIX}abc123").mkdir()  # what the build uses while it runs
    (tmp_path / f".broken-0123.so.42{STAGED_SUFFIX}").write_bytes(b"")
    assert leftovers(tmp_path) == [f".broken-0123.so.42{STAGED_SUFFIX}", f"{BUILD_PREFIX}abc123"]
