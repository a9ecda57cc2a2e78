"""SIMD evaluation of a CasADi function: one rollout per vector lane, 4 (AVX2) or 8 (AVX-512).

CasADi generates C++ for the function with ``casadi_real`` set to the vector type of
``vreal.hpp``; a few generated idioms that would be wrong on a vector are rewritten (the
``(c?x:0)`` selects become blends, the pre-C99 helper bodies are disabled so ``fabs``/``fmax``/
``fmin`` resolve to the vector overloads). The rewrite recognises exactly the idioms it knows
and raises :class:`UnsupportedSource` on any other ``?:`` so a new CasADi version can never
silently miscompile. A small C entry point packs ``lanes`` rows of the population into the
lanes (the tail padded with copies of the last row, so a pad lane never produces a spurious
NaN), calls the generated function and unpacks the outputs; Python calls it from ``threads``
threads with the GIL released (ctypes).

Every operation is the IEEE operation of the scalar C path (see ``vreal.hpp``), so the outputs
are bit-identical to it; the tests check this on random, near-singular and non-finite inputs.

Which widths a CPU can run is read from NumPy's CPU-feature table (CPUID and the OS's XSAVE
support); a library built for a width is only loaded after that check, and its width is part
of its source and flags, so of its cache key.
"""

from __future__ import annotations

import ctypes
import itertools
import os
import re
from concurrent.futures import ThreadPoolExecutor
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np

from .toolchain import (
    CFLAGS,
    CompiledLibrary,
    CompilerUnavailable,
    compile_source,
    find_program,
    generate_source,
)

#: lanes -> (CPU features needed as NumPy names them, compiler flags)
WIDTHS: dict[int, tuple[tuple[str, ...], tuple[str, ...]]] = {
    8: (("AVX512F",), ("-mavx512f",)),
    4: (("AVX2",), ("-mavx2",)),
}
#: The vector path's flags: the C path's (no fast-math, no FMA contraction) plus C++17 for
#: over-aligned ``new`` of the work arrays.
CXXFLAGS: tuple[str, ...] = (*CFLAGS, "-std=c++17")
_HEADER = Path(__file__).with_name("vreal.hpp")
REAL_TYPE = "trajbench_vreal"


class UnsupportedSource(RuntimeError):
    """The generated C++ contains an idiom the vector rewrite does not know."""


def find_cxx_compiler() -> str | None:
    """Path of the C++ compiler: ``$CXX`` if set, else the first of c++, g++, clang++ on PATH."""
    return find_program("CXX", ("c++", "g++", "clang++"))


@cache
def _cpu_features() -> frozenset[str]:
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # pragma: no cover - NumPy 1.x
        from numpy.core._multiarray_umath import __cpu_features__ as features  # type: ignore
    return frozenset(name for name, present in features.items() if present)


def cpu_lane_widths() -> tuple[int, ...]:
    """The SIMD widths this CPU (and its OS) can run, widest first; () if none."""
    have = _cpu_features()
    return tuple(w for w, (needs, _) in WIDTHS.items() if set(needs) <= have)


def check_lanes(lanes: int | None) -> int | None:
    """Validate a requested lane width: None (choose), 1 (scalar C path), 4 or 8."""
    allowed = (1, *sorted(WIDTHS))
    if lanes is None:
        return None
    if isinstance(lanes, bool) or not isinstance(lanes, int | np.integer) or lanes not in allowed:
        raise ValueError(
            f"lanes={lanes!r} is not allowed; use one of {', '.join(map(str, allowed))} "
            "(1 = scalar C, 4 = AVX2, 8 = AVX-512) or leave it unset to use the widest this CPU runs"
        )
    return int(lanes)


_SELECT = re.compile(r"\((\w+)\?([\w.+-]+):0\)")
#: ``?:`` left in the source after the rewrite that act on pointers or integers, not reals
_SAFE_TERNARY = re.compile(r"\barg\[\d+\] ?\?|\bis_dense \?")
_COMMENT = re.compile(r"/\*.*?\*/", re.S)


def vectorise_source(source: str) -> str:
    """Rewrite CasADi's generated C++ (``casadi_real`` = the vector type) for lane semantics."""
    text = source.replace(
        "#if __STDC_VERSION__ < 199901L", "#if 0 /* trajbench: vector overloads */"
    )
    text = _SELECT.sub(r"tvr_if_else_zero(\1, \2)", text)
    code = _COMMENT.sub("", text)
    code = re.sub(r"#if 0\b.*?#else", "", code, flags=re.S)
    leftovers = [
        m
        for m in re.finditer(r"\?", code)
        if not _SAFE_TERNARY.search(code, max(0, m.start() - 12), m.end())
    ]
    if leftovers:
        where = code[max(0, leftovers[0].start() - 60) : leftovers[0].end() + 40].strip()
        raise UnsupportedSource(
            f"{len(leftovers)} conditional expression(s) in the generated code are not known to "
            f"the vector rewrite, e.g. {where!r}; evaluate with lanes=1 (scalar C) and report it"
        )
    return text


def _entry_point(function: ca.Function, lanes: int) -> str:
    n_in = function.nnz_in(0)
    sizes = [function.nnz_out(k) for k in range(function.n_out())]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    total = int(offsets[-1])
    name = function.name()
    res = "\n".join(f"      res[{k}] = out + {offsets[k]};" for k in range(len(sizes)))
    return f"""
#include <vector>
/* trajbench: rows of x (rows x {n_in}, row-major) -> y (rows x {total}: the outputs side by side) */
extern "C" CASADI_SYMBOL_EXPORT int trajbench_lanes(void) {{ return TRAJBENCH_LANES; }}
extern "C" CASADI_SYMBOL_EXPORT int trajbench_batch(const double* x, double* y, long long rows) {{
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  if ({name}_work(&sz_arg, &sz_res, &sz_iw, &sz_w)) return 2;
  try {{
    std::vector<casadi_real> w(sz_w > 0 ? sz_w : 1);
    std::vector<casadi_int> iw(sz_iw > 0 ? sz_iw : 1);
    std::vector<const casadi_real*> arg(sz_arg > 1 ? sz_arg : 1);
    std::vector<casadi_real*> res(sz_res > {len(sizes)} ? sz_res : {len(sizes)});
    casadi_real in[{n_in}], out[{total}];
    for (long long start = 0; start < rows; start += TRAJBENCH_LANES) {{
      long long used = rows - start < TRAJBENCH_LANES ? rows - start : TRAJBENCH_LANES;
      for (int l = 0; l < TRAJBENCH_LANES; ++l) {{
        const double* row = x + (start + (l < used ? l : used - 1)) * {n_in};
        for (int j = 0; j < {n_in}; ++j) in[j].v[l] = row[j];
      }}
      arg[0] = in;
{res}
      if ({name}(arg.data(), res.data(), iw.data(), w.data(), 0)) return 1;
      for (long long l = 0; l < used; ++l) {{
        double* row = y + (start + l) * {total};
        for (int j = 0; j < {total}; ++j) row[j] = out[j].v[l];
      }}
    }}
  }} catch (...) {{
    return 3;
  }}
  return 0;
}}
"""


def simd_source(function: ca.Function, lanes: int) -> str:
    """The complete C++ translation unit for ``function`` at ``lanes`` lanes."""
    if function.n_in() != 1 or not function.sparsity_in(0).is_dense():
        raise ValueError("the SIMD evaluator takes functions of one dense input column")
    for k in range(function.n_out()):
        if not function.sparsity_out(k).is_dense():
            raise ValueError(
                f"output {k} of {function.name()} is sparse; the SIMD path needs dense outputs"
            )
    generated = generate_source(function, ".cpp", cpp=True, casadi_real=REAL_TYPE).decode()
    return (
        f"#define TRAJBENCH_LANES {lanes}\n"
        + _HEADER.read_text()
        + vectorise_source(generated)
        + _entry_point(function, lanes)
    )


def compile_simd(
    function: ca.Function, lanes: int, cache_dir: Path | None = None, compiler: str | None = None
) -> CompiledLibrary:
    """Compile (or find in the cache) the ``lanes``-wide library of ``function``."""
    if lanes not in WIDTHS:
        raise ValueError(f"lanes={lanes!r}: SIMD widths are {sorted(WIDTHS)}")
    compiler = compiler or find_cxx_compiler()
    if compiler is None:
        raise CompilerUnavailable("no C++ compiler found (set $CXX or install g++)")
    source = simd_source(function, lanes).encode()
    flags = (*CXXFLAGS, *WIDTHS[lanes][1])
    return compile_source(f"{function.name()}-x{lanes}", source, compiler, flags, cache_dir, ".cpp")


class SimdEvaluator:
    """``evaluate(X (P, n_in)) -> [ (P, m_k) ... ]`` through a ``lanes``-wide compiled library.

    Raises ``RuntimeError`` if this CPU cannot run ``lanes`` lanes: the library is never loaded
    then (loading would run its static initialisers, which use the wide instructions).
    """

    def __init__(
        self, function: ca.Function, lanes: int, threads: int, cache_dir: Path | None = None
    ) -> None:
        if lanes not in cpu_lane_widths():
            needs = ", ".join(WIDTHS[lanes][0]) if lanes in WIDTHS else "?"
            raise RuntimeError(
                f"lanes={lanes} needs {needs}; this CPU runs "
                f"{', '.join(map(str, cpu_lane_widths())) or 'no SIMD width'} (use lanes=1 for scalar C)"
            )
        self.lanes = lanes
        self.threads = threads
        self.library = compile_simd(function, lanes, cache_dir)
        lib = ctypes.CDLL(str(self.library.path))
        if lib.trajbench_lanes() != lanes:
            raise RuntimeError(f"{self.library.path} is not a {lanes}-lane library")
        self._batch = lib.trajbench_batch
        self._batch.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong]
        self._batch.restype = ctypes.c_int
        self._lib = lib
        self.n_in = function.nnz_in(0)
        self.sizes = [function.nnz_out(k) for k in range(function.n_out())]
        self._pool: ThreadPoolExecutor | None = None
        self._pool_pid = 0

    def _chunks(self, rows: int) -> list[tuple[int, int]]:
        """Contiguous row ranges, one per thread, cut at multiples of the lane width so only
        the last one has a partial group."""
        groups = -(-rows // self.lanes)
        parts = max(1, min(self.threads, groups))
        bounds = [min(rows, (groups * i // parts) * self.lanes) for i in range(parts + 1)]
        return [(a, b) for a, b in itertools.pairwise(bounds) if b > a]

    def evaluate(self, x: np.ndarray) -> list[np.ndarray]:
        """Outputs for every row of ``x`` (P, n_in); each output (P, m_k)."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.ndim != 2 or x.shape[1] != self.n_in:
            raise ValueError(f"x has shape {x.shape}; expected (rows, {self.n_in})")
        rows = x.shape[0]
        y = np.empty((rows, sum(self.sizes)))
        if rows:
            chunks = self._chunks(rows)

            def run(bounds: tuple[int, int]) -> int:
                a, b = bounds
                return int(self._batch(x[a:].ctypes.data, y[a:].ctypes.data, b - a))

            if len(chunks) == 1:
                codes = [run(chunks[0])]
            else:
                if self._pool is None or self._pool_pid != os.getpid():
                    # a forked child inherits the pool object but not its threads: make its own
                    self._pool = ThreadPoolExecutor(
                        self.threads, thread_name_prefix="trajbench-simd"
                    )
                    self._pool_pid = os.getpid()
                codes = list(self._pool.map(run, chunks))
            if any(codes):
                raise RuntimeError(f"the SIMD rollout failed (codes {codes})")
        offsets = np.concatenate([[0], np.cumsum(self.sizes)]).astype(int)
        return [y[:, offsets[k] : offsets[k + 1]].copy() for k in range(len(self.sizes))]

    def __del__(self) -> None:
        pool = getattr(self, "_pool", None)
        if pool is not None:
            pool.shutdown(wait=False)
