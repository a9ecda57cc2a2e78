"""Which path evaluates a population of rollouts: SIMD, scalar C or CasADi's virtual machine.

:class:`BatchEvaluator` takes a single-column CasADi function and picks the fastest path this
machine runs: the SIMD library (:mod:`~problems.planning.simd`), else the scalar C library
(compiled and cached by :mod:`~problems.planning.toolchain`), else, without a C compiler, the
same function in CasADi's virtual machine (one warning). All paths compute the same IEEE
operations in the same order, so F and G are bit-identical across them (tested).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

import casadi as ca
import numpy as np

from algorithms.core.options import check_int

from . import simd
from .toolchain import CompiledLibrary, CompilerUnavailable, compile_function, warn_once

Backend = Literal["auto", "compiled", "vm"]
BACKENDS: tuple[str, ...] = ("auto", "compiled", "vm")


class BatchEvaluator:
    """Evaluates a single-column CasADi function over a population in one call.

    ``function`` maps a column ``x (n_in×1)`` to outputs ``y_k (m_k×1)``; ``evaluate(X)`` with
    ``X (P, n_in)`` returns a list of arrays ``(P, m_k)``.

    Paths, all giving bit-identical numbers (tested): the SIMD library
    (:mod:`~problems.planning.simd`, ``lanes`` = 8 with AVX-512, 4 with AVX2: one rollout per
    vector lane), the scalar C library (``lanes`` = 1: the population mapped inside CasADi with
    ``threads`` worker threads) and CasADi's virtual machine (``backend="vm"``, or ``"auto"``
    without a C compiler). ``lanes=None`` takes the widest width this CPU runs, falling back to
    scalar C with one warning when there is no C++ compiler. ``path`` names the one in use.
    """

    def __init__(
        self,
        function: ca.Function,
        backend: Backend = "auto",
        threads: int | None = None,
        cache_dir: Path | None = None,
        lanes: int | None = None,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend={backend!r} is not one of {', '.join(BACKENDS)}")
        self.threads = check_threads(threads)
        lanes = simd.check_lanes(lanes)
        if backend == "vm" and lanes not in (None, 1):
            raise ValueError(f"lanes={lanes} needs the compiled backend; backend='vm' has no lanes")
        self.library: CompiledLibrary | None = None
        self.backend = "vm"
        self.lanes = 1
        self._simd: simd.SimdEvaluator | None = None
        base = function
        if backend in ("auto", "compiled"):
            # the SIMD library is tried first: when it loads, the scalar library is never
            # needed, so a new graph costs one compilation, not two
            chosen = self._simd_width(lanes)
            no_cxx: CompilerUnavailable | None = None
            if chosen != 1:
                try:
                    self._simd = simd.SimdEvaluator(function, chosen, self.threads, cache_dir)
                    self.library = self._simd.library
                    self.lanes = chosen
                    self.backend = "compiled"
                except CompilerUnavailable as exc:
                    if lanes is not None:
                        raise
                    no_cxx = exc
            if self._simd is None:
                try:
                    self.library = compile_function(function, cache_dir)
                    base = ca.external(function.name(), str(self.library.path))
                    self.backend = "compiled"
                except CompilerUnavailable as exc:
                    if backend == "compiled" or lanes not in (None, 1):
                        raise
                    warn_once(
                        "no C compiler",
                        f"{exc}; evaluating with CasADi's virtual machine instead (same "
                        "numbers, roughly 100x slower). Install gcc or set $CC to compile.",
                    )
                if no_cxx is not None and self.backend == "compiled":
                    warn_once(
                        "no C++ compiler",
                        f"{no_cxx}; evaluating with the scalar C path instead (same numbers, "
                        "about 5x slower). Install g++ or set $CXX for the SIMD path.",
                    )
        self._base = base
        self._maps: dict[int, ca.Function] = {}

    @staticmethod
    def _simd_width(lanes: int | None) -> int:
        """The vector width to try: ``lanes`` if this CPU runs it (else ``ValueError``), the
        widest it runs for ``None``, 1 (scalar) if it runs none or ``lanes`` is 1."""
        if lanes == 1:
            return 1
        widths = simd.cpu_lane_widths()
        if lanes is not None and lanes not in widths:
            raise ValueError(
                f"lanes={lanes} is not available on this CPU (it runs "
                f"{', '.join(map(str, widths)) or 'no SIMD width'}); use lanes=1 for scalar C"
            )
        return lanes if lanes is not None else (widths[0] if widths else 1)

    @property
    def path(self) -> str:
        """The evaluation path in use: ``"vm"``, ``"scalar"``, ``"avx2x4"`` or ``"avx512x8"``."""
        if self.backend == "vm":
            return "vm"
        return {1: "scalar", 4: "avx2x4", 8: "avx512x8"}[self.lanes]

    def _mapped(self, n: int) -> ca.Function:
        mapped = self._maps.get(n)
        if mapped is None:
            workers = min(self.threads, n)
            mapped = self._base.map(n, "thread", workers) if workers > 1 else self._base.map(n)
            if len(self._maps) > 16:  # population sizes rarely vary; keep the cache small
                self._maps.clear()
            self._maps[n] = mapped
        return mapped

    def evaluate(self, x: np.ndarray) -> list[np.ndarray]:
        """Outputs for every row of ``x`` (P, n_in); each output (P, m_k)."""
        x = np.ascontiguousarray(x, dtype=float)
        if self._simd is not None:
            return self._simd.evaluate(x)
        out = self._mapped(x.shape[0]).call([ca.DM(x.T)])
        return [np.array(o, dtype=float).T for o in out]


def check_threads(threads: int | None) -> int:
    """The number of evaluation threads: ``threads`` if it is a positive integer, every core
    this process may run on for ``None``; anything else raises ``ValueError``."""
    if threads is None:
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # pragma: no cover - non-Linux
            return max(1, os.cpu_count() or 1)
    return check_int("threads", threads, remedy="or None for all cores")


class BoundEvaluator:
    """A shared :class:`BatchEvaluator` whose input rows are ``[x; p]``, bound to one ``p``:
    ``evaluate(X (P, k))`` appends ``p`` (n_p,) to every row. Many problems of one compiled
    rollout (the same graph with other scene parameters) share the evaluator this way; its
    ``backend``, ``path``, ``lanes``, ``threads`` and ``library`` are the shared one's."""

    def __init__(self, shared: BatchEvaluator, fixed: np.ndarray) -> None:
        self.shared = shared
        self.fixed = np.asarray(fixed, dtype=float).ravel()

    backend = property(lambda self: self.shared.backend)
    path = property(lambda self: self.shared.path)
    lanes = property(lambda self: self.shared.lanes)
    threads = property(lambda self: self.shared.threads)
    library = property(lambda self: self.shared.library)

    def rows(self, x: np.ndarray) -> np.ndarray:
        """``[x; p]`` for every row of ``x`` (P, k): (P, k + n_p)."""
        x = np.asarray(x, dtype=float)
        return np.hstack([x, np.broadcast_to(self.fixed, (x.shape[0], self.fixed.size))])

    def evaluate(self, x: np.ndarray) -> list[np.ndarray]:
        """Outputs for every row of ``x`` (P, k) with ``p`` appended; each output (P, m_k)."""
        return self.shared.evaluate(self.rows(x))
