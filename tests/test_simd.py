"""The SIMD evaluator: bit-identical to the scalar C path and the VM, lane by lane.

Widths the CPU of the test machine cannot run are skipped (and named in the skip reason).
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import problems
from problems.planning import simd, toolchain
from problems.planning.compiled import BatchEvaluator
from problems.planning.rollout import build_rollout

WIDTHS = sorted(simd.WIDTHS)
AVAILABLE = simd.cpu_lane_widths()


def _width(lanes: int):
    return pytest.param(
        lanes,
        marks=pytest.mark.skipif(
            lanes not in AVAILABLE, reason=f"this CPU cannot run {lanes} lanes"
        ),
    )


def same_bits(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise: identical bit patterns, or both NaN (NaN payloads are not promised)."""
    return (a.view(np.int64) == b.view(np.int64)) | (np.isnan(a) & np.isnan(b))


def special_function() -> ca.Function:
    """Every operation the vector type implements, on two inputs."""
    x = ca.SX.sym("x", 2)
    a, b = x[0], x[1]
    outs = [
        a + b, a - b, a * b, a / b, -a, ca.fabs(a), ca.sqrt(a), ca.floor(a), ca.ceil(a),
        ca.fmax(a, b), ca.fmin(a, b), a < b, a <= b, a > b, a >= b, a == b, a != b,
        ca.logic_not(a), ca.logic_and(a, b), ca.logic_or(a, b),
        ca.if_else(a > 0, b, -b), ca.if_else(a, 1 / b, 0), ca.atan2(a, b), ca.sin(a), ca.cos(b),
        a**2, ca.mmin(ca.vertcat(a, b)), ca.fmax(ca.fabs(a), 0.0) * 2.0 - 1.0,
    ]  # fmt: skip
    return ca.Function("special", [x], [ca.vertcat(*outs)])


def special_inputs() -> np.ndarray:
    values = [0.0, -0.0, 1.0, -1.0, 0.5, -2.5, 1e308, -1e-310, np.inf, -np.inf, np.nan, 3.0]
    return np.array([[u, v] for u in values for v in values])


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("simd-cache")


@pytest.mark.parametrize("lanes", [_width(w) for w in WIDTHS])
def test_every_operation_is_bit_identical_on_special_values(lanes: int, cache: Path) -> None:
    fn = special_function()
    x = special_inputs()
    vm = BatchEvaluator(fn, "vm", 1).evaluate(x)[0]
    scalar = BatchEvaluator(fn, "compiled", 1, cache, lanes=1).evaluate(x)[0]
    vector = BatchEvaluator(fn, "compiled", 2, cache, lanes=lanes).evaluate(x)[0]
    # CasADi's VM returns the first argument of fmax/fmin(+0, -0), C's fmax the second: the
    # one difference between the VM and compiled code, the sign of a zero
    signed_zero = (scalar == 0) & (vm == 0)
    assert (same_bits(scalar, vm) | signed_zero).all()
    assert not (signed_zero & ~same_bits(scalar, vm))[
        :, [c for c in range(28) if c not in (9, 10, 26)]
    ].any()
    bad = ~same_bits(vector, scalar)
    assert not bad.any(), (
        f"first mismatch at {np.argwhere(bad)[0]} for input {x[np.argwhere(bad)[0][0]]}"
    )


@pytest.fixture(scope="module")
def rollout() -> ca.Function:
    p = problems.get_problem("paper", n_steps=24)
    return build_rollout(p.robot, p.settings).function


def hard_inputs(n_random: int = 45) -> np.ndarray:
    """Random rows in the bounds, near-singular cosine denominators, out-of-range and
    non-finite values: 61 rows, not a multiple of any lane width."""
    rng = np.random.default_rng(7)
    lo = np.r_[np.full(6, 1e3), np.full(6, -np.pi)]
    hi = np.r_[np.full(6, 1e4), np.full(6, np.pi)]
    rows = list(rng.uniform(lo, hi, (n_random, 12)))
    base = rng.uniform(lo, hi, 12)
    t_f = 40.0
    for j in range(3):  # cos(ωt_f + φ) = cos φ when φ = −ωt_f/2: the denominator vanishes
        r = base.copy()
        r[6 + j] = -np.pi / r[j] * t_f
        rows.append(r)
    for value in (1e6, -1e10, 1e300):  # huge phases
        r = base.copy()
        r[6:] = value
        rows.append(r)
    r = base.copy()
    r[:6] = 1e-3  # tiny periods: ω of thousands of rad/s
    rows.append(r)
    for value in (np.nan, np.inf, -np.inf):
        for col in (0, 9):
            r = base.copy()
            r[col] = value
            rows.append(r)
    r = base.copy()
    r[3] = 0.0  # zero period: division by zero
    rows.append(r)
    r = base.copy()
    r[:] = base[0]
    rows.append(r)
    r = base.copy()
    r[6:] = 0.0
    rows.append(r)
    return np.array(rows)


@pytest.fixture(scope="module")
def reference(rollout: ca.Function, cache: Path) -> tuple[np.ndarray, list[np.ndarray]]:
    x = hard_inputs()
    vm = BatchEvaluator(rollout, "vm", 2).evaluate(x)
    scalar = BatchEvaluator(rollout, "compiled", 2, cache, lanes=1).evaluate(x)
    for a, b in zip(vm, scalar, strict=True):
        assert same_bits(a, b).all(), "the VM and the scalar C path differ"
    return x, scalar


@pytest.mark.parametrize("lanes", [_width(w) for w in WIDTHS])
def test_rollout_is_bit_identical_to_scalar_and_vm(
    lanes: int, rollout: ca.Function, cache: Path, reference
) -> None:
    x, scalar = reference
    assert np.isfinite(scalar[0]).all(axis=1).sum() > 40  # the random rows are regular
    assert not np.isfinite(scalar[0]).all(axis=1).all()  # and some hard ones are not
    ev = BatchEvaluator(rollout, "compiled", 2, cache, lanes=lanes)
    assert ev.path == {4: "avx2x4", 8: "avx512x8"}[lanes]
    for a, b in zip(ev.evaluate(x), scalar, strict=True):
        assert same_bits(a, b).all()
    # every row in other lane positions, with other neighbours, and short tails
    perm = np.random.default_rng(3).permutation(len(x))
    for a, b in zip(ev.evaluate(x[perm]), scalar, strict=True):
        assert same_bits(a, b[perm]).all()
    for n in (1, lanes - 1, lanes + 1):
        for a, b in zip(ev.evaluate(x[-n:]), scalar, strict=True):
            assert same_bits(a, b[-n:]).all()


@pytest.mark.parametrize("lanes", [_width(w) for w in WIDTHS])
def test_a_non_finite_lane_never_changes_its_neighbours(
    lanes: int, rollout: ca.Function, cache: Path
) -> None:
    rng = np.random.default_rng(11)
    x = rng.uniform(
        np.r_[np.full(6, 1e3), np.full(6, -3)], np.r_[np.full(6, 1e4), np.full(6, 3)], (lanes, 12)
    )
    ev = BatchEvaluator(rollout, "compiled", 1, cache, lanes=lanes)
    clean = ev.evaluate(x)
    poisoned = x.copy()
    poisoned[lanes // 2, [1, 7]] = np.nan
    dirty = ev.evaluate(poisoned)
    keep = np.arange(lanes) != lanes // 2
    assert np.isnan(dirty[0][lanes // 2]).any()
    for a, b in zip(dirty, clean, strict=True):
        assert same_bits(a[keep], b[keep]).all()


def test_library_for_each_width_has_its_own_cache_key(rollout: ca.Function, cache: Path) -> None:
    if not AVAILABLE:
        pytest.skip("this CPU runs no SIMD width")
    libs = {w: simd.compile_simd(rollout, w, cache) for w in WIDTHS}
    assert len({lib.path for lib in libs.values()}) == len(WIDTHS)
    assert all(f"-x{w}-" in lib.path.name for w, lib in libs.items())


def test_unsupported_width_is_refused_before_the_library_is_loaded(
    rollout: ca.Function, cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(simd, "cpu_lane_widths", lambda: (4,))

    def no_loading(*_a, **_k):
        raise AssertionError("a library was loaded on a CPU that cannot run it")

    monkeypatch.setattr(simd.ctypes, "CDLL", no_loading)
    with pytest.raises(ValueError, match=r"lanes=8 is not available on this CPU \(it runs 4\)"):
        BatchEvaluator(rollout, "compiled", 1, cache, lanes=8)
    with pytest.raises(RuntimeError, match="lanes=8 needs AVX512F"):
        simd.SimdEvaluator(rollout, 8, 1, cache)


def test_lanes_option_is_validated() -> None:
    for bad in (0, 2, 16, "8", True, 4.5):
        with pytest.raises(ValueError, match=r"lanes=.* is not allowed; use one of 1, 4, 8"):
            problems.get_problem("paper", n_steps=24, lanes=bad)
    with pytest.raises(ValueError, match="backend='vm' has no lanes"):
        BatchEvaluator(special_function(), "vm", 1, lanes=4)


def test_without_a_cxx_compiler_the_scalar_path_is_used_with_one_warning(
    rollout: ca.Function, cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if not AVAILABLE:
        pytest.skip("this CPU runs no SIMD width")
    monkeypatch.setattr(simd, "find_cxx_compiler", lambda: None)
    monkeypatch.setattr(toolchain, "_WARNED", set())
    with pytest.warns(RuntimeWarning, match="no C\\+\\+ compiler found"):
        ev = BatchEvaluator(rollout, "compiled", 1, cache)
    assert ev.path == "scalar"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        BatchEvaluator(rollout, "compiled", 1, cache)  # the warning is given once
    with pytest.raises(simd.CompilerUnavailable):
        BatchEvaluator(rollout, "compiled", 1, cache, lanes=AVAILABLE[0])


def test_unknown_conditional_in_generated_code_fails_loudly() -> None:
    good = "a01=(a02?a03:0);\n  a04=arg[0]? arg[0][1] : 0;\n"
    assert simd.vectorise_source(good).startswith("a01=tvr_if_else_zero(a02, a03);")
    with pytest.raises(
        simd.UnsupportedSource, match=r"not known to the vector rewrite.*a05\?a06:a07"
    ):
        simd.vectorise_source(good + "a04=(a05?a06:a07);\n")


_CHILD = """
import json, sys
from benchmark import Experiment, run_experiment
lanes = json.loads(sys.argv[2])
opts = {"n_steps": 100} if lanes is None else {"n_steps": 100, "lanes": lanes}
exp = Experiment(problems=[("paper", opts)], algorithms=["nsga2", "mopso"], seeds=2,
                 budget=200, pop=20, out=sys.argv[1], name="lanes")
res = run_experiment(exp)
fronts = res.fronts().sort_values(["key", "f0", "f1", "f2"])
print(json.dumps({
    "tidy": res.tidy().sort_values(["problem", "algorithm", "seed", "indicator"]).to_dict("list"),
    "fronts": fronts.drop(columns=["problem", "algorithm"]).to_dict("list"),
    "paths": sorted(set(res.records()["details.evaluator_path"])),
}))
"""


@pytest.mark.skipif(not AVAILABLE, reason="this CPU runs no SIMD width")
def test_fresh_processes_on_different_paths_give_identical_tables(tmp_path: Path) -> None:
    runs = {}
    forced = list(AVAILABLE[1:])  # narrower widths this CPU also runs
    for lanes in (None, *forced, 1):
        proc = subprocess.run(
            [sys.executable, "-c", _CHILD, str(tmp_path / str(lanes)), json.dumps(lanes)],
            capture_output=True, text=True, check=False, cwd=Path(__file__).parents[1], timeout=600,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        runs[lanes] = json.loads(proc.stdout.strip().splitlines()[-1])
    assert runs[None]["paths"] == [{4: "avx2x4", 8: "avx512x8"}[AVAILABLE[0]]]
    assert runs[1]["paths"] == ["scalar"]
    assert len(runs[1]["fronts"]["key"]) > 4
    # same keys (lanes is execution-only), same front points to the bit, same tables
    for lanes in (*forced, 1):
        assert runs[lanes]["fronts"] == runs[None]["fronts"], lanes
        assert runs[lanes]["tidy"] == runs[None]["tidy"], lanes
