"""Numerics version 2: cos/sin from basic IEEE operations inside the CasADi graph."""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import problems
from problems.planning.settings import PlanningSettings
from problems.planning.settings_io import settings_from_options
from problems.planning.toolchain import compile_function, find_compiler
from problems.robot import trig

needs_compiler = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")

#: π to 60 digits, an independent check of the series below.
PI_DIGITS = "3.14159265358979323846264338327950288419716939937510582097494"


def exact_pi() -> Fraction:
    """π by Machin's formula 16·atan(1/5) − 4·atan(1/239), exact partial sums (error < 10^-160)."""

    def atan_inv(n: int, terms: int) -> Fraction:
        return sum((Fraction((-1) ** k, (2 * k + 1) * n ** (2 * k + 1)) for k in range(terms)),
                   Fraction(0))  # fmt: skip

    return 16 * atan_inv(5, 120) - 4 * atan_inv(239, 40)


def truncate(value: Fraction, bits: int) -> Fraction:
    """``value`` > 0 truncated to ``bits`` significant bits."""
    exponent = math.floor(math.log2(value))
    scale = Fraction(2) ** (bits - 1 - exponent)
    return Fraction(math.floor(value * scale)) / scale


def significant_bits(value: float) -> int:
    numerator = abs(Fraction(value)).numerator
    while numerator % 2 == 0:
        numerator //= 2
    return numerator.bit_length()


def vm_sincos() -> ca.Function:
    x = ca.SX.sym("x")
    return ca.Function("trig_sincos", [x], list(trig.sincos(x)))


def evaluate(function: ca.Function, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    out = function.map(x.size)(ca.DM(x.reshape(1, -1)))
    return np.array(out[0]).ravel(), np.array(out[1]).ravel()


def test_constants_are_those_derived_from_exact_arithmetic() -> None:
    pi = exact_pi()
    assert abs(pi - Fraction(PI_DIGITS)) < Fraction(1, 10**58)
    half_pi = pi / 2
    c1 = truncate(half_pi, 33)
    c2 = truncate(half_pi - c1, 33)
    assert Fraction(trig.C1) == c1 and Fraction(trig.C2) == c2
    assert trig.C3 == float(half_pi - c1 - c2)  # Fraction -> float rounds to nearest
    assert abs(half_pi - c1 - c2 - Fraction(trig.C3)) < Fraction(1, 2**120)
    assert trig.TWO_OVER_PI == float(2 / pi)
    assert significant_bits(trig.C1) <= 33 and significant_bits(trig.C2) <= 33
    for k in (trig.K_EXACT, -trig.K_EXACT, 777_777, 3):  # k·C1, k·C2 are exact
        assert Fraction(k * trig.C1) == k * Fraction(trig.C1)
        assert Fraction(k * trig.C2) == k * Fraction(trig.C2)
    for i, c in enumerate(trig.SIN_COEFFS):  # r³ .. r^17
        assert c == float(Fraction((-1) ** (i + 1), math.factorial(2 * i + 3)))
    for i, c in enumerate(trig.COS_COEFFS):  # r⁴ .. r^16
        assert c == float(Fraction((-1) ** i, math.factorial(2 * i + 4)))
    # the first neglected Taylor terms at |r| = π/4 are below 1/20 ulp (2^-52 relative)
    r = float(pi / 4)
    n_sin, n_cos = 2 * len(trig.SIN_COEFFS) + 3, 2 * len(trig.COS_COEFFS) + 4
    assert (n_sin, n_cos) == (19, 18)
    assert r**n_sin / math.factorial(n_sin) / math.sin(r) < 2.0**-62
    assert r**n_cos / math.factorial(n_cos) / math.cos(r) < 2.0**-58


@pytest.mark.parametrize("lo", [-10.0, -np.pi])
def test_within_one_ulp_of_libm(lo: float) -> None:
    x = np.random.default_rng(11).uniform(lo, -lo, 100_000)
    cos_x, sin_x = evaluate(vm_sincos(), x)
    for mine, ref in ((cos_x, [math.cos(v) for v in x]), (sin_x, [math.sin(v) for v in x])):
        ref = np.array(ref)
        ulps = np.abs(mine - ref) / np.spacing(np.abs(ref))
        # measured: max 1 ulp, 84–89% identical to glibc (and correctly rounded)
        assert ulps.max() <= 1.0
        assert np.mean(mine == ref) > 0.8
    if np.finfo(np.longdouble).nmant >= 63:  # x87 sinl/cosl: the true error, measured < 1.45 ulp
        xl = x.astype(np.longdouble)
        for mine, ref in ((cos_x, np.cos(xl)), (sin_x, np.sin(xl))):
            spacing = np.spacing(np.abs(ref.astype(float))).astype(np.longdouble)
            assert float((np.abs(mine - ref) / spacing).max()) < 1.5


def test_exact_values_and_non_finite_inputs() -> None:
    fn = vm_sincos()
    x = np.array([0.0, -0.0, 1e-300, -5e-324, np.inf, -np.inf, np.nan])
    cos_x, sin_x = evaluate(fn, x)
    assert cos_x[:4].tolist() == [1.0] * 4
    assert sin_x[:4].tolist() == [0.0, -0.0, 1e-300, -5e-324]
    assert np.signbit(sin_x[:4]).tolist() == [False, True, False, True]
    assert np.isnan(cos_x[4:]).all() and np.isnan(sin_x[4:]).all()
    # at the doubles nearest m·π/2 one of them is ±1, the other ±(x − m·π/2) to < 1e-30
    pi = exact_pi()
    m = np.arange(-16, 17)
    x = m * (np.pi / 2)
    cos_x, sin_x = evaluate(fn, x)
    for mi, xi, c, s in zip(m, x, cos_x, sin_x, strict=True):
        d = float(Fraction(float(xi)) - mi * pi / 2)
        assert (c, s) == [(1.0, d), (-d, 1.0), (-1.0, -d), (d, -1.0)][mi % 4]


@needs_compiler
def test_compiled_c_gives_the_same_bits_as_the_virtual_machine(tmp_path: Path) -> None:
    fn = vm_sincos()
    lib = compile_function(fn, tmp_path)
    compiled = ca.external(fn.name(), str(lib.path))
    rng = np.random.default_rng(12)
    x = np.r_[rng.uniform(-10, 10, 20_000), rng.uniform(-2e6, 2e6, 5000), 1e15, -1e300, 0.0, -0.0]
    for a, b in zip(evaluate(fn, x), evaluate(compiled, x), strict=True):
        assert np.array_equal(a.view(np.int64), b.view(np.int64))
    for a, b in zip(evaluate(fn, np.array([np.inf, np.nan])), evaluate(compiled, np.array([np.inf, np.nan])), strict=True):  # fmt: skip
        assert np.isnan(a).all() and np.isnan(b).all()


def test_the_numerics_setting_is_validated() -> None:
    assert PlanningSettings().numerics == 2
    message = r"numerics=.* not allowed.*\{1, 2\} \(1 = libm.*December 2026; 2 = in-graph"
    for bad in (0, 3, True, 2.0, "2"):
        with pytest.raises(ValueError, match=message):
            PlanningSettings(numerics=bad)  # type: ignore[arg-type]
    assert settings_from_options({"numerics": 1.0}).numerics == 1  # TOML may give floats
    with pytest.raises(ValueError, match=r"numerics=3"):
        problems.get_problem("paper", numerics=3)
    with pytest.raises(ValueError, match=r"numerics=7"):
        trig.sincos_for(7)
    assert trig.sincos_for(1) is trig.libm_sincos and trig.sincos_for(2) is trig.sincos
    assert problems.describe("paper").options["numerics"] == 2


def test_numerics_versions_agree_closely_but_not_bitwise() -> None:
    # n_steps = 80: at 40 (dt = 1 s, K_p·dt = 3) the explicit-Euler IK diverges on every row
    v1, v2 = (problems.get_problem("paper", n_steps=80, numerics=n, backend="vm") for n in (1, 2))
    x = np.random.default_rng(13).uniform(v1.xl, v1.xu, (32, 12))
    f1, g1 = v1.evaluator.evaluate(x)
    f2, g2 = v2.evaluator.evaluate(x)
    regular = (g1[:, 1] < 1) & (g2[:, 1] < 1)  # rows whose joint angles did not blow up
    assert regular.sum() >= 20
    # measured: ≤ 4e-12 relative (f2, a third difference, is the most sensitive)
    np.testing.assert_allclose(f2[regular], f1[regular], rtol=1e-9, atol=0)
    np.testing.assert_allclose(g2[regular], g1[regular], rtol=1e-9, atol=1e-15)
    assert not np.array_equal(f1[regular], f2[regular])
    for i in np.flatnonzero(regular)[:2]:  # the trace graph uses the same cos/sin
        sim = v2.simulate(x[i])
        assert np.array_equal(sim.F, f2[i]) and np.array_equal(sim.G, g2[i])


@needs_compiler
def test_version_2_rollouts_are_bit_identical_in_c_and_the_virtual_machine() -> None:
    # n_steps = 120 as in test_problem, so a full test run compiles this rollout once
    fast, vm = (problems.get_problem("paper", n_steps=120, backend=b) for b in ("compiled", "vm"))
    x = np.random.default_rng(14).uniform(fast.xl, fast.xu, (50, 12))
    for a, b in zip(fast.evaluator.evaluate(x), vm.evaluator.evaluate(x), strict=True):
        assert np.array_equal(a.view(np.int64), b.view(np.int64))


def vm_atan2() -> ca.Function:
    y, x = ca.SX.sym("y"), ca.SX.sym("x")
    return ca.Function("trig_atan2", [y, x], [trig.atan2(y, x)])


def atan2_of(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    fn = vm_atan2()
    return np.array(fn.map(y.size)(ca.DM(y.reshape(1, -1)), ca.DM(x.reshape(1, -1)))).ravel()


def test_atan2_constants_are_exact_arctangents_of_the_stored_points() -> None:
    pi = exact_pi()
    assert trig.PI_HI + trig.PI_LO == pytest.approx(math.pi, abs=0)
    assert abs(Fraction(trig.PI_HI) + Fraction(trig.PI_LO) - pi) < Fraction(1, 2**106)
    for c, hi, lo in zip(trig.ATAN_POINTS, trig.ATAN_HI, trig.ATAN_LO, strict=True):
        assert abs(lo) <= math.ulp(hi) / 2 if hi else lo == 0.0
        # tan(hi + lo) = c to far below an ulp: tan by the exact series of sin/cos in rationals
        a = Fraction(hi) + Fraction(lo)
        sin_a = sum((Fraction((-1) ** k) * a ** (2 * k + 1) / math.factorial(2 * k + 1) for k in range(40)), Fraction(0))  # fmt: skip
        cos_a = sum((Fraction((-1) ** k) * a ** (2 * k) / math.factorial(2 * k) for k in range(40)), Fraction(0))  # fmt: skip
        assert abs(sin_a / cos_a - Fraction(c)) < Fraction(1, 2**100)
    for k, switch in enumerate(trig.ATAN_SWITCH, start=1):  # between neighbouring points
        assert trig.ATAN_POINTS[k - 1] < switch < trig.ATAN_POINTS[k]


def test_atan2_is_within_two_ulps_of_libm_and_exact_at_special_points() -> None:
    rng = np.random.default_rng(13)
    n = 60_000
    cases = {
        "unit square": (rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)),
        # what the rollouts compute: the angle of a near-identity rotation, y = sin ≥ 0
        "small angles": (rng.uniform(0, 1e-2, n), 1 - rng.uniform(0, 1e-4, n)),
        "wide range": (10 ** rng.uniform(-8, 8, n) * rng.choice([-1, 1], n),
                       10 ** rng.uniform(-8, 8, n) * rng.choice([-1, 1], n)),
    }  # fmt: skip
    for name, (y, x) in cases.items():
        mine, ref = atan2_of(y, x), np.arctan2(y, x)
        ulps = np.abs(mine - ref) / np.spacing(np.abs(ref))
        # measured: max 2 ulp (1 for small angles), 75–84 % identical to glibc
        assert ulps.max() <= (1.0 if name == "small angles" else 2.0), name
        assert np.mean(mine == ref) > 0.7, name
    y = np.array([0.0, 0.0, 1.0, 1.0, -1.0, 1.0, 0.0, 1e-300, np.nan, 1.0])
    x = np.array([1.0, -1.0, 0.0, 1.0, -1.0, -1.0, 0.0, 1.0, 1.0, np.nan])
    got = atan2_of(y, x)
    assert got[:8].tolist() == [0.0, math.pi, math.pi / 2, math.pi / 4, -3 * math.pi / 4,
                                3 * math.pi / 4, 0.0, 1e-300]  # fmt: skip
    assert np.isnan(got[8:]).all()


@needs_compiler
def test_atan2_compiled_gives_the_same_bits_as_the_virtual_machine(tmp_path: Path) -> None:
    fn = vm_atan2()
    compiled = ca.external(fn.name(), str(compile_function(fn, tmp_path).path))
    rng = np.random.default_rng(14)
    y, x = rng.normal(size=20_000) * 10 ** rng.uniform(-5, 5, 20_000), rng.normal(size=20_000)
    a = np.array(fn.map(y.size)(y.reshape(1, -1), x.reshape(1, -1))).ravel()
    b = np.array(compiled.map(y.size)(y.reshape(1, -1), x.reshape(1, -1))).ravel()
    assert np.array_equal(a.view(np.int64), b.view(np.int64))
