"""cos and sin of CasADi expressions from basic IEEE-754 operations only ("numerics version 2").

Why
---
``ca.sin``/``ca.cos`` end up as calls of the C library's ``sin``/``cos`` (in CasADi's virtual
machine, in the generated C code, and in any vectorised evaluator, which would call a vector
library instead). Their results are only guaranteed to within an ulp or so and differ between
libm versions, operating systems and scalar/vector code paths, so one rollout could give
different bits on different machines or paths. :func:`sincos` computes both from ``+ − * ``,
``floor``, comparisons and selections, each of which IEEE 754 defines to the bit (correctly
rounded, round to nearest). As long as nothing reassociates the operations or fuses them into
FMAs (the C code is compiled with ``-ffp-contract=off`` and without ``-ffast-math``; CasADi's SX
graph keeps the order written here), every path and every machine computes the same bits.

Method
------
1. Range reduction x = k·π/2 + r with k = floor(x·2/π + ½), |r| ≲ π/4, by the Cody–Waite
   three-part split π/2 ≈ C1 + C2 + C3: r = ((x − k·C1) − k·C2) − k·C3. C1 and C2 have at
   most 33 significant bits, so k·C1 and k·C2 are exact for |k| ≤ 2^20, and x − k·C1 is exact
   (Sterbenz) because x and k·C1 are within a factor of two of each other; C3 is the double
   nearest the rest, so |π/2 − C1 − C2 − C3| < 2^-120 and r is accurate to about an ulp.
2. Taylor polynomials on |r| ≤ π/4, evaluated by Horner's rule in z = r²:
   sin r = r + r·(z·S0 + z²·S(z)) through r^17, written with the factor r outside so that
   sin(−0) = −0. cos r = w + ((1 − w) − z/2) +
   z²·C(z) through r^16, with w = 1 − z/2 and its exact rounding error (1 − w) − z/2 added back
   (fdlibm's compensation), which keeps cos within an ulp where 1 − z/2 cancels. The first
   neglected terms at |r| = π/4 are 1.2·10^-19 (sin) and 2.8·10^-18 (cos) relative, below
   1/20 ulp.
3. Quadrant q = k − 4·floor(k/4) ∈ {0, 1, 2, 3}: odd quadrants exchange sin and cos and the
   signs follow from q. The exchange is a selection written as a difference, ``(odd ? 0 : a)
   − (odd ? b : 0)``, so that a −0 survives it (a sum would turn it into +0), and the signs are
   multiplications by ±1 = 1 − 2·[condition], which also keep −0 and are cheaper than
   selections.

Constants
---------
π is computed in exact rational arithmetic (Machin's formula, error < 10^-160);
C1 and C2 are π/2 and π/2 − C1 truncated to 33 significant bits, C3 = π/2 − C1 − C2 and
TWO_OVER_PI = 2/π rounded to the nearest double. The polynomial coefficients are ±1/n! rounded
to the nearest double. ``tests/test_trig.py`` re-derives every constant from exact arithmetic.

Accuracy and range
------------------
Measured on random points in [−10, 10] and [−π, π] against 120-bit mpmath (3·10^5 points) and
x87 ``sinl``/``cosl`` (3·10^5 per interval): every result is within 1 ulp of the correctly
rounded value (the true error is below 1.5 ulp) and within 1 ulp of glibc's (itself ≤ 0.52 ulp); about 84% (89% for
sin on [−π, π]) are correctly rounded and identical to glibc's. Exact: sin(±0) = ±0,
cos(±0) = 1, sin(x) = x for tiny x. ±inf and NaN give NaN. The reduction is exact for
|x| ≤ 2^20·π/2 ≈ 1.6·10^6 (error ≤ 2.3 ulp there); beyond, k·C1 rounds and the absolute error
grows like |x|·2^-53 (≈ 10^-8 at |x| = 10^8, 10^-2 at 10^14); for |x| ≳ 10^16 the results are
meaningless and from about 10^20 on they leave [−1, 1] or become ±inf/NaN. Everything stays
deterministic, and the rollouts see arguments of a few radians unless a decision vector is far
outside its bounds or the IK diverges.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from math import factorial

import casadi as ca

#: ``x -> (cos x, sin x)`` elementwise on a CasADi SX expression.
SinCos = Callable[[ca.SX], tuple[ca.SX, ca.SX]]

#: π/2 ≈ C1 + C2 + C3 (Cody–Waite); C1, C2 have ≤ 33 significant bits, C3 is rounded.
C1 = float.fromhex("0x1.921fb544p+0")
C2 = float.fromhex("0x1.0b4611a6p-34")
C3 = float.fromhex("0x1.3198a2e037073p-69")
#: 2/π rounded to the nearest double.
TWO_OVER_PI = float.fromhex("0x1.45f306dc9c883p-1")
#: |k| up to which k·C1 and k·C2 are exact, i.e. |x| ≲ 2^20·π/2 reduces exactly.
K_EXACT = 2**20

#: sin r = r + r·Σ_i SIN_COEFFS[i]·z^(i+1), z = r²: (−1)^(i+1)/(2i+3)!, terms r³ .. r^17.
SIN_COEFFS: tuple[float, ...] = tuple(
    float(Fraction((-1) ** (i + 1), factorial(2 * i + 3))) for i in range(8)
)
#: cos r = 1 − z/2 + z²·Σ_i COS_COEFFS[i]·z^i: (−1)^i/(2i+4)!, terms r⁴ .. r^16.
COS_COEFFS: tuple[float, ...] = tuple(
    float(Fraction((-1) ** i, factorial(2 * i + 4))) for i in range(7)
)


def _horner(coeffs: tuple[float, ...], z: ca.SX) -> ca.SX:
    """Σ_i coeffs[i]·z^i by Horner's rule (highest degree first)."""
    acc = ca.SX(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        acc = acc * z + c
    return acc


def sincos(x: ca.SX) -> tuple[ca.SX, ca.SX]:
    """``(cos x, sin x)`` elementwise (same shape as ``x``), within 1 ulp, from ``+ − *``,
    ``floor``, comparisons and selections only: bit-identical in CasADi's virtual machine and in
    compiled C on every machine. See the module docstring for method, accuracy and range."""
    x = ca.SX(x)
    k = ca.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * C1) - k * C2) - k * C3
    z = r * r
    z2 = z * z
    sin_r = r + r * (z * SIN_COEFFS[0] + z2 * _horner(SIN_COEFFS[1:], z))
    half_z = 0.5 * z
    w = 1.0 - half_z
    cos_r = w + (((1.0 - w) - half_z) + z2 * _horner(COS_COEFFS, z))
    q = k - 4.0 * ca.floor(0.25 * k)  # 0, 1, 2, 3 (NaN for non-finite x)
    q1, q2, q3 = q == 1.0, q == 2.0, q == 3.0
    odd = ca.logic_or(q1, q3)
    even = ca.logic_not(odd)
    # The exchange gives sin_r or −cos_r, and cos_r or −sin_r; the signs fix the minus.
    # q: sin x = sin_r, cos_r, −sin_r, −cos_r and cos x = cos_r, −sin_r, −cos_r, sin_r.
    sign_12 = 1.0 - 2.0 * (q1 + q2)  # −1 in quadrants 1 and 2
    sign_23 = 1.0 - 2.0 * (q >= 2.0)  # −1 in quadrants 2 and 3
    sin_x = (ca.if_else(even, sin_r, 0) - ca.if_else(odd, cos_r, 0)) * sign_12
    cos_x = (ca.if_else(even, cos_r, 0) - ca.if_else(odd, sin_r, 0)) * sign_23
    return cos_x, sin_x


def _atan_fraction(c: Fraction, bits: int = 512) -> Fraction:
    """arctan(c) for rational 0 ≤ c ≤ 0.6 to within 2^-(bits − 12), by its Taylor series in
    fixed point: integers in units of 2^-bits, summed until the terms vanish (fewer than 400
    terms, each off by a few units). Exact rationals give the same doubles but took 0.1 s at
    import, their denominators growing with every term."""
    x = (c.numerator << bits) // c.denominator
    x2 = (x * x) >> bits
    total, power, k, sign = 0, x, 1, 1
    while power:
        total += sign * (power // k)
        power = (power * x2) >> bits
        k, sign = k + 2, -sign
    return Fraction(total, 1 << bits)


def _hi_lo(value: Fraction) -> tuple[float, float]:
    """``value`` as an unevaluated sum of two doubles (hi = nearest double, lo = the rest)."""
    hi = float(value)
    return hi, float(value - Fraction(hi))


def _pi_fraction() -> Fraction:
    """π to ~10^-160 by Machin's formula, exactly in rationals."""

    def arctan_inv(n: int, terms: int) -> Fraction:
        total, power = Fraction(0), Fraction(1, n)
        for k in range(terms):
            total += Fraction((-1) ** k, 2 * k + 1) * power
            power /= n * n
        return total

    return 16 * arctan_inv(5, 120) - 4 * arctan_inv(239, 60)


_PI = _pi_fraction()
#: reduction points c_k ≈ tan(k·π/12), k = 0..3, as doubles; ATAN_HI/LO[k] = arctan(c_k) exactly
#: (to 2^-106) for the rounded c_k, so the identity below holds for the constants as stored
ATAN_POINTS: tuple[float, ...] = (0.0, 2.0 - 3.0**0.5, 1.0 / 3.0**0.5, 1.0)
_ATAN_EXACT = [Fraction(0), *(_atan_fraction(Fraction(c)) for c in ATAN_POINTS[1:3]), _PI / 4]
ATAN_HI: tuple[float, ...] = tuple(_hi_lo(a)[0] for a in _ATAN_EXACT)
ATAN_LO: tuple[float, ...] = tuple(_hi_lo(a)[1] for a in _ATAN_EXACT)
#: switch points between the c_k: tan((2k − 1)·π/24), k = 1..3 (any nearby values would do)
ATAN_SWITCH: tuple[float, ...] = (0.13165249758739583, 0.41421356237309503, 0.7673269879789604)
PI_HI, PI_LO = _hi_lo(_PI)
HALF_PI_HI, HALF_PI_LO = _hi_lo(_PI / 2)
#: arctan u = u + u·Σ_i ATAN_COEFFS[i]·z^(i+1), z = u², (−1)^(i+1)/(2i+3): terms u³ .. u^19,
#: enough for |u| ≤ tan(π/24) ≈ 0.132 (first neglected term < 2^-60 relative)
ATAN_COEFFS: tuple[float, ...] = tuple(
    float(Fraction((-1) ** (i + 1), 2 * i + 3)) for i in range(9)
)


def atan2(y: ca.SX, x: ca.SX) -> ca.SX:
    """atan2(y, x) elementwise (rad, in [−π, π]) from basic IEEE operations, like
    :func:`sincos`: bit-identical on every path and machine.

    Method: with t = min(|x|, |y|)/max(|x|, |y|) ∈ [0, 1], choose the point c_k ≈ tan(kπ/12)
    nearest t and use arctan t = arctan c_k + arctan u, u = (t − c_k)/(1 + t·c_k), |u| ≤ 0.132,
    with arctan c_k stored as a sum of two doubles and arctan u a Taylor polynomial to u^19;
    then π/2 − a if |y| > |x|, π − a if x < 0, negated if y < 0. Within about 1 ulp of glibc
    (measured in ``tests/test_trig.py``). Differences from C's atan2, none of which the
    rollouts meet (they take the angle of a rotation, y ≥ 0, finite): y = −0 gives +0 or +π
    (C: −0, −π), atan2(0, 0) = 0 for either sign of x, an infinite argument gives NaN.
    """
    y, x = ca.SX(y), ca.SX(x)
    ax, ay = ca.fabs(x), ca.fabs(y)
    swap = ay > ax
    num = ca.if_else(swap, ax, ay)
    den = ca.if_else(swap, ay, ax)
    t = num / ca.if_else(den == 0.0, 1.0, den)
    k1, k2, k3 = t > ATAN_SWITCH[0], t > ATAN_SWITCH[1], t > ATAN_SWITCH[2]

    def pick(values: tuple[float, ...]) -> ca.SX:
        v0, v1, v2, v3 = values
        return ca.if_else(k3, v3, ca.if_else(k2, v2, ca.if_else(k1, v1, v0)))

    c, a_hi, a_lo = pick(ATAN_POINTS), pick(ATAN_HI), pick(ATAN_LO)
    u = (t - c) / (1.0 + t * c)
    z = u * u
    atan_u = u + u * (z * _horner(ATAN_COEFFS, z))
    a = a_hi + (a_lo + atan_u)  # arctan t ∈ [0, π/4]
    a = ca.if_else(swap, HALF_PI_HI - (a - HALF_PI_LO), a)
    a = ca.if_else(x < 0.0, PI_HI - (a - PI_LO), a)
    return a * (1.0 - 2.0 * (y < 0.0))


#: ``(y, x) -> atan2(y, x)`` elementwise on CasADi SX expressions.
Atan2 = Callable[[ca.SX, ca.SX], ca.SX]
#: The atan2 of each numerics version: libm's (1) or :func:`atan2` (2).
ATAN2_BY_NUMERICS: dict[int, Atan2] = {1: ca.atan2, 2: atan2}


def libm_sincos(x: ca.SX) -> tuple[ca.SX, ca.SX]:
    """``(ca.cos(x), ca.sin(x))``: the C library's functions (numerics version 1)."""
    return ca.cos(x), ca.sin(x)


#: The cos/sin of each numerics version (see ``PlanningSettings.numerics``).
SINCOS_BY_NUMERICS: dict[int, SinCos] = {1: libm_sincos, 2: sincos}


def sincos_for(numerics: int) -> SinCos:
    """The ``x -> (cos x, sin x)`` of numerics version ``numerics`` (1: libm, 2: :func:`sincos`)."""
    try:
        return SINCOS_BY_NUMERICS[numerics]
    except KeyError:
        raise ValueError(
            f"numerics={numerics!r} is not a numerics version; use one of "
            f"{', '.join(map(str, SINCOS_BY_NUMERICS))}"
        ) from None
