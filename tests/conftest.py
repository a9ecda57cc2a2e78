"""Shared set-up.

Compiled rollouts go to a cache of this test session (removed at its end), so tests never
touch ~/.cache and never reuse a library another session built. The session's processes
share it: pytest-xdist's workers (started with the environment of the controller, which
made the cache) and every subprocess a test starts. The cache is safe for concurrent
builders (one lock per library, each renamed into place), and a test that counts builds uses
a cache of its own.

Registrations are undone: what a test registers (a problem, an algorithm, an indicator, a
suite, or the installed plug-ins it loads) is gone after it, and what a test module's own
fixtures register is gone after the module, so no test sees what another left behind,
whatever the order and whichever worker runs it.

A test that runs longer than pyproject's ``timeout`` (a slow study: :data:`SLOW_TIMEOUT`)
fails with the stack of every thread, so a hang is a red test with its place, not a CI run
that never ends.

The report header names what the results depend on: the CPU, the instruction sets NumPy's
vectorised functions dispatch to, and the SIMD widths of the compiled evaluator that run here
(the others are skipped, and say so).
"""

from __future__ import annotations

import os
import platform
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

#: set by the process that made the session's cache, so that the others reuse it
_SESSION_VAR = "TRAJBENCH_TEST_SESSION_CACHE"

if os.environ.get("PYTEST_XDIST_WORKER") and os.environ.get(_SESSION_VAR):
    _CACHE, _OWNER = os.environ[_SESSION_VAR], False
else:
    _CACHE, _OWNER = tempfile.mkdtemp(prefix="trajbench-test-cache-"), True
    os.environ[_SESSION_VAR] = _CACHE
os.environ["TRAJBENCH_CACHE_DIR"] = _CACHE  # set at import: subprocesses of every test inherit it


def pytest_unconfigure(config: pytest.Config) -> None:
    if _OWNER:
        shutil.rmtree(_CACHE, ignore_errors=True)


def _registrations() -> tuple[dict[Any, Any], dict[str, Any]]:
    """The project's entries in catalogue's registry, and the plug-in loader's state (the
    registries that register their built-ins on first use are read first, so the built-ins
    are in the snapshot and a restore never takes them out)."""
    import catalogue

    import algorithms
    import problems
    from benchmark import figures, plugins

    algorithms.names()
    figures.names()
    problems.names()
    problems.suite_names()
    entries = {k: v for k, v in catalogue.REGISTRY.items() if k and k[0] == "trajbench"}
    state = {name: getattr(plugins, name) for name in _PLUGIN_STATE}
    return entries, {k: v.copy() if isinstance(v, dict) else v for k, v in state.items()}


def _restore(saved: tuple[dict[Any, Any], dict[str, Any]]) -> None:
    import catalogue

    from benchmark import plugins

    entries, state = saved
    for key in [k for k in catalogue.REGISTRY if k and k[0] == "trajbench" and k not in entries]:
        del catalogue.REGISTRY[key]
    catalogue.REGISTRY.update(entries)
    for name, value in state.items():
        setattr(plugins, name, value)


#: what benchmark.plugins remembers of the plug-ins it loaded
_PLUGIN_STATE = ("_loaded", "_broken", "_clashes", "_provenance", "_entry_point_sources")


@pytest.fixture(scope="module", autouse=True)
def _registrations_of_the_module() -> Iterator[None]:
    saved = _registrations()
    yield
    _restore(saved)


@pytest.fixture(autouse=True)
def _registrations_of_the_test() -> Iterator[None]:
    saved = _registrations()
    yield
    _restore(saved)


#: seconds a slow study may take before it counts as hung (the default tests get pyproject's)
SLOW_TIMEOUT = 4 * 3600


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.get_closest_marker("slow") and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(SLOW_TIMEOUT))


def cpu_model() -> str:
    """The CPU's model name (Linux), else what the platform module says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def pytest_report_header(config: pytest.Config) -> list[str]:
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    from problems.planning import simd

    dispatch = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    disabled = os.environ.get("NPY_DISABLE_CPU_FEATURES", "")
    widths = simd.cpu_lane_widths()
    skipped = sorted(set(simd.WIDTHS) - set(widths))
    return [
        f"cpu: {cpu_model()} ({os.cpu_count()} logical CPUs)",
        f"numpy dispatch: {', '.join(dispatch) or 'baseline only'}"
        + (f" (NPY_DISABLE_CPU_FEATURES={disabled})" if disabled else ""),
        "evaluator paths: vm, compiled C (1 lane)"
        + "".join(f", SIMD {w} lanes" for w in sorted(widths))
        + (f"; skipped: {', '.join(f'SIMD {w} lanes' for w in skipped)}" if skipped else ""),
    ]
