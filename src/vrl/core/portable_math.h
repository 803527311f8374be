#pragma once
// Arithmetic whose result does not depend on the instruction set the build targets.

#include <array>
#include <bit>
#include <cstdint>
#include <limits>

/// Compiles a hot loop for the baseline, AVX2 and AVX-512 and picks one at load time by the CPU
/// (GCC's and clang's function multiversioning). Safe only for loops of portable arithmetic
/// (plain adds and multiplies, no contraction, sums in a fixed order): those give the same bits
/// at every vector width, which scripts/portability-check.sh and the clone test check.
#if defined(__x86_64__) && !defined(VRL_NO_MULTIVERSION)
#define VRL_MULTIVERSION __attribute__((target_clones("default", "avx2", "avx512f")))
#else
#define VRL_MULTIVERSION
#endif

namespace vrl::core {

/// c ? a : b by a bit mask instead of a branch, so that loops over it vectorise at any -O level
/// and -ftrapping-math (GCC does not if-convert a floating-point select there).
inline double portable_select(bool c, double a, double b) {
  const std::uint64_t m = -static_cast<std::uint64_t>(c);
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(a) & m) | (std::bit_cast<std::uint64_t>(b) & ~m));
}

/// The most values portable_exp_block takes at once.
inline constexpr int kExpBlock = 64;

/// y[j] = e^(x[j] - shift) for j < n <= kExpBlock, the same bits in every build (baseline x86-64,
/// x86-64-v3 or AVX-512, vectorised or not) and for every n; y may be x. Cody-Waite reduction
/// x = n ln2 + r with |r| <= ln2/2, then a degree-13 Taylor polynomial in Horner form (truncation
/// below 0.01 ulp; measured error within 2 ulp of std::exp). Every operation is a plain IEEE add
/// or multiply, so the build must not contract them into FMAs (vrl builds with -ffp-contract=off).
/// Results below 2^-1022 (x < -708.39) flush to +0 and results above DBL_MAX are +inf; a NaN
/// stays NaN. Each stage runs over the whole block before the next, so the Horner steps of
/// different values are independent work a CPU can overlap, where one value's thirteen dependent
/// steps would leave it waiting on each.
// always inlined: each caller's clone (VRL_MULTIVERSION) then vectorises it for its own ISA
[[gnu::always_inline]] inline void portable_exp_block(const double* x, double shift, double* y, int n) {
  constexpr double kLog2e = 1.4426950408889634;
  // ln 2 split so that n * kLn2Hi is exact for |n| < 2^11
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  // adding 1.5 * 2^52 rounds to the nearest integer (ties to even) in the low mantissa bits
  constexpr double kShift = 0x1.8p52;
  constexpr double kUnderflow = -708.39;  // e^x < 2^-1022 below this
  constexpr double kOverflow = 709.78;    // e^x > DBL_MAX above this
  // 1/k! for k = 13 .. 2, then 1 and 1
  constexpr double kCoef[14] = {1.6059043836821613e-10, 2.08767569878681e-09,   2.505210838544172e-08,
                                2.755731922398589e-07,  2.7557319223985893e-06, 2.48015873015873e-05,
                                0.0001984126984126984,  0.001388888888888889,   0.008333333333333333,
                                0.041666666666666664,   0.16666666666666666,    0.5,
                                1.0,                    1.0};
  alignas(64) double v[kExpBlock], kd[kExpBlock], r[kExpBlock], p[kExpBlock];
  for (int j = 0; j < n; ++j) {
    v[j] = x[j] - shift;
    double xc = portable_select(v[j] < kUnderflow, kUnderflow, v[j]);
    xc = portable_select(xc > kOverflow, kOverflow, xc);
    kd[j] = xc * kLog2e + kShift;
    const double k = kd[j] - kShift;
    r[j] = (xc - k * kLn2Hi) - k * kLn2Lo;
    p[j] = kCoef[0];
  }
  for (int i = 1; i < 14; ++i) {
    for (int j = 0; j < n; ++j) p[j] = p[j] * r[j] + kCoef[i];
  }
  for (int j = 0; j < n; ++j) {
    // 2^k from the integer in kd's low bits, k in [-1022, 1024] after the clamp, as two factors
    // 2^k1 * 2^k2 with k1, k2 in [-511, 512] (the first product is exact). Only 64-bit adds and
    // logical shifts, which every x86-64 vector unit has, so the loop vectorises at baseline ISA.
    const std::uint64_t m = (std::bit_cast<std::uint64_t>(kd[j]) & 0xFFFFFFFFFFFFFull) - 0x8000000000000ull + 1024u;
    const std::uint64_t h = m >> 1;
    const double s1 = std::bit_cast<double>((h - 512u + 1023u) << 52);
    const double s2 = std::bit_cast<double>((m - h - 512u + 1023u) << 52);
    double e = (p[j] * s1) * s2;
    e = portable_select(v[j] < kUnderflow, 0.0, e);
    e = portable_select(v[j] > kOverflow, std::numeric_limits<double>::infinity(), e);
    y[j] = portable_select(v[j] != v[j], v[j], e);
  }
}

/// y[k] = e^(x[k] - shift) for k < n, block by block; y may be x.
[[gnu::always_inline]] inline void portable_exp_n(const double* x, double shift, double* y, int n) {
  for (int k = 0; k < n; k += kExpBlock) portable_exp_block(x + k, shift, y + k, n - k < kExpBlock ? n - k : kExpBlock);
}

/// e^x, the same bits in every build; see portable_exp_block.
inline double portable_exp(double x) {
  double y;
  portable_exp_block(&x, 0.0, &y, 1);
  return y;
}

/// sin, cos, tan's inverses, log and tanh with the same bits on every CPU. glibc chooses its
/// FMA or non-FMA variant of these at run time by the CPU, and the two differ in the last bit
/// now and then, so that one seed gave other run files on a CPU without FMA. These call
/// SLEEF's deterministic scalar functions (the "cinz" pure-C variants, no FMA, error within
/// 1 ulp), which do not dispatch on the CPU. Domains and special values are C99's.
double portable_sin(double x);
double portable_cos(double x);
double portable_atan(double x);
double portable_atan2(double y, double x);
double portable_acos(double x);
double portable_log(double x);
double portable_tanh(double x);

/// Two sines, two cosines or two atan2s in one call, the bits of two portable_sin,
/// portable_cos or portable_atan2 calls at about the cost of one (SSE2 lanes of SLEEF's
/// consistent variants on x86-64; two scalar calls elsewhere).
std::array<double, 2> portable_sin2(double a, double b);
std::array<double, 2> portable_cos2(double a, double b);
std::array<double, 2> portable_atan2_2(double y0, double x0, double y1, double x1);

/// Sum of n doubles in a fixed order that no compiler flag or vector width changes: eight
/// running partial sums over the index modulo 8, added pairwise at the end.
inline double portable_sum(const double* a, int n) {
  double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int k = 0;
  for (; k + 8 <= n; k += 8) {
    for (int j = 0; j < 8; ++j) acc[j] += a[k + j];
  }
  for (int j = 0; k < n; ++k, ++j) acc[j] += a[k];
  return ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
}

/// Dot product of two n-vectors in portable_sum's fixed order.
inline double portable_dot(const double* a, const double* b, int n) {
  double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int k = 0;
  for (; k + 8 <= n; k += 8) {
    for (int j = 0; j < 8; ++j) acc[j] += a[k + j] * b[k + j];
  }
  for (int j = 0; k < n; ++k, ++j) acc[j] += a[k] * b[k];
  return ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
}

}  // namespace vrl::core
