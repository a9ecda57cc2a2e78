/* trajbench: a double-precision SIMD "real" for CasADi-generated C++ (one rollout per lane).
 *
 * CasADi's code generator writes every scalar as `casadi_real`; compiled as C++ with
 * casadi_real = trajbench_vreal, the same generated function evaluates TRAJBENCH_LANES
 * rollouts at once. Every operation here is the IEEE operation the scalar C path performs, lane
 * by lane, so the two paths give bit-identical numbers:
 *
 *   + - * / sqrt floor fabs  are exact IEEE operations in both paths (no FMA: -ffp-contract=off);
 *   comparisons and ! && ||  return 1.0 / 0.0 per lane, as CasADi's C code does;
 *   fmax / fmin              follow C's rule: a NaN argument yields the other argument, and
 *                            for equal arguments (+0, -0) the second one (glibc's maxsd/minsd);
 *   sin cos atan2 ...        call libm lane by lane (the same libm as the scalar path).
 *
 * TRAJBENCH_LANES (4 or 8) is defined by the includer; 4 needs AVX2, 8 needs AVX-512F. The
 * library built from this header is only ever loaded on a CPU that has those instructions.
 */
#ifndef TRAJBENCH_VREAL_HPP
#define TRAJBENCH_VREAL_HPP

#include <immintrin.h>
#include <math.h>

#if TRAJBENCH_LANES == 8
typedef double trajbench_vd __attribute__((vector_size(64)));
typedef long long trajbench_vi __attribute__((vector_size(64)));
#define TRAJBENCH_SPLAT(d) d, d, d, d, d, d, d, d
#elif TRAJBENCH_LANES == 4
typedef double trajbench_vd __attribute__((vector_size(32)));
typedef long long trajbench_vi __attribute__((vector_size(32)));
#define TRAJBENCH_SPLAT(d) d, d, d, d
#else
#error "TRAJBENCH_LANES must be 4 or 8"
#endif

struct trajbench_vreal {
  trajbench_vd v;
  trajbench_vreal() : v{} {}
  trajbench_vreal(double d) : v{TRAJBENCH_SPLAT(d)} {}
  trajbench_vreal(int d) : trajbench_vreal(static_cast<double>(d)) {}
  trajbench_vreal(long long d) : trajbench_vreal(static_cast<double>(d)) {}
  explicit trajbench_vreal(trajbench_vd x) : v(x) {}
};

typedef trajbench_vreal tvr;

static inline tvr tvr_mask(trajbench_vi m) {
  const trajbench_vd one = trajbench_vd{} + 1.0, zero = trajbench_vd{};
  return tvr(m ? one : zero);
}

static inline tvr operator+(tvr a, tvr b) { return tvr(a.v + b.v); }
static inline tvr operator-(tvr a, tvr b) { return tvr(a.v - b.v); }
static inline tvr operator*(tvr a, tvr b) { return tvr(a.v * b.v); }
static inline tvr operator/(tvr a, tvr b) { return tvr(a.v / b.v); }
static inline tvr operator-(tvr a) { return tvr(-a.v); }
static inline tvr operator+(tvr a) { return a; }
static inline tvr& operator+=(tvr& a, tvr b) { a.v += b.v; return a; }
static inline tvr& operator-=(tvr& a, tvr b) { a.v -= b.v; return a; }
static inline tvr& operator*=(tvr& a, tvr b) { a.v *= b.v; return a; }
static inline tvr& operator/=(tvr& a, tvr b) { a.v /= b.v; return a; }

static inline tvr operator<(tvr a, tvr b) { return tvr_mask(a.v < b.v); }
static inline tvr operator<=(tvr a, tvr b) { return tvr_mask(a.v <= b.v); }
static inline tvr operator>(tvr a, tvr b) { return tvr_mask(a.v > b.v); }
static inline tvr operator>=(tvr a, tvr b) { return tvr_mask(a.v >= b.v); }
static inline tvr operator==(tvr a, tvr b) { return tvr_mask(a.v == b.v); }
static inline tvr operator!=(tvr a, tvr b) { return tvr_mask(a.v != b.v); }
/* C's truth: any non-zero value, NaN included, is true */
static inline tvr operator!(tvr a) { return tvr_mask(a.v == 0.0); }
static inline tvr operator&&(tvr a, tvr b) { return tvr_mask((a.v != 0.0) & (b.v != 0.0)); }
static inline tvr operator||(tvr a, tvr b) { return tvr_mask((a.v != 0.0) | (b.v != 0.0)); }

/* CasADi's (c ? x : 0): a select, never a product (0 * inf would be NaN) */
static inline tvr tvr_if_else_zero(tvr c, tvr x) {
  return tvr(c.v != 0.0 ? x.v : trajbench_vd{});
}

static inline tvr fabs(tvr a) {
  const trajbench_vi sign = (trajbench_vi{} + 1) << 63;
  return tvr((trajbench_vd)((trajbench_vi)a.v & ~sign));
}
static inline tvr fmax(tvr x, tvr y) {
  trajbench_vd m = x.v > y.v ? x.v : y.v;
  return tvr(y.v != y.v ? x.v : m);
}
static inline tvr fmin(tvr x, tvr y) {
  trajbench_vd m = x.v < y.v ? x.v : y.v;
  return tvr(y.v != y.v ? x.v : m);
}

#if TRAJBENCH_LANES == 8
static inline tvr sqrt(tvr a) { return tvr((trajbench_vd)_mm512_sqrt_pd((__m512d)a.v)); }
static inline tvr floor(tvr a) {
  return tvr((trajbench_vd)_mm512_roundscale_pd((__m512d)a.v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
}
static inline tvr ceil(tvr a) {
  return tvr((trajbench_vd)_mm512_roundscale_pd((__m512d)a.v, _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC));
}
#else
static inline tvr sqrt(tvr a) { return tvr((trajbench_vd)_mm256_sqrt_pd((__m256d)a.v)); }
static inline tvr floor(tvr a) { return tvr((trajbench_vd)_mm256_floor_pd((__m256d)a.v)); }
static inline tvr ceil(tvr a) { return tvr((trajbench_vd)_mm256_ceil_pd((__m256d)a.v)); }
#endif

/* rare functions: libm per lane, so they round exactly as the scalar path */
#define TRAJBENCH_LANEWISE1(f)                                        \
  static inline tvr f(tvr a) {                                        \
    trajbench_vd r;                                                   \
    for (int i = 0; i < TRAJBENCH_LANES; ++i) r[i] = ::f(a.v[i]);     \
    return tvr(r);                                                    \
  }
#define TRAJBENCH_LANEWISE2(f)                                        \
  static inline tvr f(tvr a, tvr b) {                                 \
    trajbench_vd r;                                                   \
    for (int i = 0; i < TRAJBENCH_LANES; ++i) r[i] = ::f(a.v[i], b.v[i]); \
    return tvr(r);                                                    \
  }
TRAJBENCH_LANEWISE1(sin)
TRAJBENCH_LANEWISE1(cos)
TRAJBENCH_LANEWISE1(tan)
TRAJBENCH_LANEWISE1(asin)
TRAJBENCH_LANEWISE1(acos)
TRAJBENCH_LANEWISE1(atan)
TRAJBENCH_LANEWISE1(exp)
TRAJBENCH_LANEWISE1(log)
TRAJBENCH_LANEWISE1(tanh)
TRAJBENCH_LANEWISE2(atan2)
TRAJBENCH_LANEWISE2(pow)
TRAJBENCH_LANEWISE2(fmod)

#endif
