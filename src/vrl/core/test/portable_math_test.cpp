#include "vrl/core/portable_math.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "vrl/core/rng.h"
#include "vrl/core/units.h"

namespace vrl::core {
namespace {

// ulps between two positive finite doubles
double ulps(double a, double b) {
  return std::abs(a - b) / (std::nextafter(b, std::numeric_limits<double>::infinity()) - b);
}

TEST(PortableExp, WithinTwoUlpOfStdExpOverTheWholeRange) {
  Rng rng(7);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = -708.0 + 1417.0 * rng.uniform();
    worst = std::max(worst, ulps(portable_exp(x), std::exp(x)));
  }
  // the basis' own range: log-activations relative to the largest, in [-50, 0]
  for (int i = 0; i < 200000; ++i) {
    const double x = -50.0 * rng.uniform();
    worst = std::max(worst, ulps(portable_exp(x), std::exp(x)));
  }
  EXPECT_LE(worst, 2.0);
}

TEST(PortableExp, ExactWhereExpIsExactAndEdgesAreIeee) {
  EXPECT_EQ(portable_exp(0.0), 1.0);
  EXPECT_EQ(portable_exp(-0.0), 1.0);
  EXPECT_EQ(portable_exp(-1000.0), 0.0);
  EXPECT_EQ(portable_exp(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_EQ(portable_exp(1000.0), std::numeric_limits<double>::infinity());
  EXPECT_EQ(portable_exp(std::numeric_limits<double>::infinity()), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(portable_exp(std::numeric_limits<double>::quiet_NaN())));
  // 2^1023.9... is the largest: still finite, within 2 ulp
  EXPECT_LE(ulps(portable_exp(709.7), std::exp(709.7)), 2.0);
  EXPECT_LE(ulps(portable_exp(-708.0), std::exp(-708.0)), 2.0);
  EXPECT_LE(ulps(portable_exp(1.0), std::exp(1.0)), 1.0);
}

// The hash was taken from the one-value-at-a-time exp that the learner's files were made with
// (before the block form, baseline and x86-64-v3 builds alike).
TEST(PortableExp, TheSameBitsAsTheScalarFormTheRunsWereMadeWith) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the result bits
  for (int i = 0; i <= 65536; ++i) {
    const std::uint64_t b = std::bit_cast<std::uint64_t>(portable_exp(-750.0 + 1500.0 * i / 65536.0));
    for (int k = 0; k < 8; ++k) h = (h ^ ((b >> (8 * k)) & 0xFF)) * 1099511628211ull;
  }
  EXPECT_EQ(h, 0x5b02700caaea27b5ull);
}

TEST(PortableExp, ABlockGivesEveryValueTheBitsOfOneCall) {
  Rng rng(3);
  constexpr double kShift = 0.75;
  const double inf = std::numeric_limits<double>::infinity();
  // a length that is no multiple of the block, edge values among ordinary ones
  std::vector<double> x(3 * kExpBlock + 5);
  for (double& v : x) v = -60.0 * rng.uniform();
  const double edges[] = {-inf, inf, std::numeric_limits<double>::quiet_NaN(), -0.0, 0.0, -708.39 + kShift,
                          709.78 + kShift, -1000.0, 1000.0, 1e-300};
  for (std::size_t i = 0; i < std::size(edges); ++i) x[7 * i + 3] = edges[i];
  std::vector<double> y(x.size());
  portable_exp_n(x.data(), kShift, y.data(), static_cast<int>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double one = portable_exp(x[i] - kShift);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(y[i]), std::bit_cast<std::uint64_t>(one)) << "x = " << x[i];
  }
  // in place, as the basis calls it
  portable_exp_n(x.data(), kShift, x.data(), static_cast<int>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(x[i]), std::bit_cast<std::uint64_t>(y[i])) << "index " << i;
  }
}

TEST(PortableSelect, PicksBitForBit) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(portable_select(true, -0.0, 0.0)), std::bit_cast<std::uint64_t>(-0.0));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(portable_select(false, -0.0, 0.0)), std::bit_cast<std::uint64_t>(0.0));
  EXPECT_TRUE(std::isnan(portable_select(true, std::numeric_limits<double>::quiet_NaN(), 1.0)));
  EXPECT_EQ(portable_select(false, std::numeric_limits<double>::quiet_NaN(), 1.0), 1.0);
}

// ulps between two finite doubles of either sign, measured at the larger magnitude
double ulps_signed(double a, double b) {
  if (a == b) return 0.0;
  const double m = std::max(std::abs(a), std::abs(b));
  return std::abs(a - b) / (std::nextafter(m, std::numeric_limits<double>::infinity()) - m);
}

TEST(PortableLibm, WithinTwoUlpOfGlibcWhereVrlCallsThem) {
  Rng rng(11);
  struct Case {
    const char* name;
    double (*ours)(double);
    double (*theirs)(double);
    double lo, hi;
  };
  const Case cases[] = {
      {"sin", portable_sin, [](double x) { return std::sin(x); }, -10.0, 10.0},
      {"cos", portable_cos, [](double x) { return std::cos(x); }, -10.0, 10.0},
      {"atan", portable_atan, [](double x) { return std::atan(x); }, -50.0, 50.0},
      {"acos", portable_acos, [](double x) { return std::acos(x); }, -1.0, 1.0},
      {"log", portable_log, [](double x) { return std::log(x); }, 1e-300, 1.0},
      {"tanh", portable_tanh, [](double x) { return std::tanh(x); }, -20.0, 20.0},
  };
  for (const auto& c : cases) {
    double worst = 0.0;
    for (int i = 0; i < 100000; ++i) {
      const double x = c.lo + (c.hi - c.lo) * rng.uniform();
      worst = std::max(worst, ulps_signed(c.ours(x), c.theirs(x)));
    }
    EXPECT_LE(worst, 2.0) << c.name;
  }
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double y = rng.uniform() * 2.0 - 1.0, x = rng.uniform() * 2.0 - 1.0;
    worst = std::max(worst, ulps_signed(portable_atan2(y, x), std::atan2(y, x)));
  }
  EXPECT_LE(worst, 2.0) << "atan2";
}

TEST(PortableLibm, KnownValuesAndC99Edges) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(portable_sin(0.0), 0.0);
  EXPECT_EQ(portable_cos(0.0), 1.0);
  EXPECT_LE(ulps_signed(portable_sin(kPi / 6.0), 0.5), 1.0);
  EXPECT_EQ(portable_log(1.0), 0.0);
  EXPECT_EQ(portable_log(0.0), -inf);
  EXPECT_TRUE(std::isnan(portable_log(-1.0)));
  EXPECT_LE(ulps_signed(portable_log(std::exp(1.0)), 1.0), 1.0);
  EXPECT_EQ(portable_tanh(0.0), 0.0);
  EXPECT_EQ(portable_tanh(inf), 1.0);
  EXPECT_EQ(portable_tanh(-inf), -1.0);
  EXPECT_LE(ulps_signed(portable_acos(-1.0), kPi), 1.0);
  EXPECT_LE(ulps_signed(portable_atan(1.0), kPi / 4.0), 1.0);
  // the estimator's pole angle lives in every quadrant
  EXPECT_LE(ulps_signed(portable_atan2(1.0, -1.0), 3.0 * kPi / 4.0), 1.0);
  EXPECT_LE(ulps_signed(portable_atan2(-1.0, -1.0), -3.0 * kPi / 4.0), 1.0);
  EXPECT_EQ(portable_atan2(0.0, 1.0), 0.0);
  for (double x : {0.1, 0.7, 3.0}) {
    EXPECT_EQ(portable_tanh(-x), -portable_tanh(x));
    EXPECT_EQ(portable_sin(-x), -portable_sin(x));
    EXPECT_EQ(portable_cos(-x), portable_cos(x));
  }
}

// The claim is "the same bits on every CPU": a checksum of each function over a fixed set of
// inputs, taken on the machine that chose these functions (AMD EPYC, AVX-512), is checked on
// whichever CPU runs the suite. A change of SLEEF's version that changed its results would
// change every run file too, and must show here first.
TEST(PortableLibm, PairsGiveTheBitsOfTwoCalls) {
  Rng rng(5);
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  int checked = 0;
  for (int i = 0; i < 200000; ++i) {
    // the servo's joint angles lie within a few radians; some calls take tiny and huge ones
    const double scale = i % 100 == 0 ? 1e6 : (i % 100 == 1 ? 1e-9 : 7.0);
    const double a = scale * (2.0 * rng.uniform() - 1.0), b = scale * (2.0 * rng.uniform() - 1.0);
    const auto s = portable_sin2(a, b);
    const auto c = portable_cos2(a, b);
    const auto t = portable_atan2_2(a, b, b, a);
    ASSERT_EQ(bits(s[0]), bits(portable_sin(a))) << a;
    ASSERT_EQ(bits(s[1]), bits(portable_sin(b))) << b;
    ASSERT_EQ(bits(c[0]), bits(portable_cos(a))) << a;
    ASSERT_EQ(bits(c[1]), bits(portable_cos(b))) << b;
    ASSERT_EQ(bits(t[0]), bits(portable_atan2(a, b))) << a << ", " << b;
    ASSERT_EQ(bits(t[1]), bits(portable_atan2(b, a))) << b << ", " << a;
    ++checked;
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (double v : {0.0, -0.0, inf, -inf, 1e300, -1e-310}) {
    EXPECT_EQ(bits(portable_sin2(v, 1.0)[0]), bits(portable_sin(v))) << v;
    EXPECT_EQ(bits(portable_cos2(1.0, v)[1]), bits(portable_cos(v))) << v;
    EXPECT_EQ(bits(portable_atan2_2(v, -1.0, 1.0, v)[0]), bits(portable_atan2(v, -1.0))) << v;
  }
  EXPECT_EQ(checked, 200000);
}

TEST(PortableLibm, TheSameBitsAsOnTheReferenceMachine) {
  const auto hash = [](double (*f)(double), double lo, double hi) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the result bits
    for (int i = 0; i <= 4096; ++i) {
      const std::uint64_t b = std::bit_cast<std::uint64_t>(f(lo + (hi - lo) * i / 4096.0));
      for (int k = 0; k < 8; ++k) h = (h ^ ((b >> (8 * k)) & 0xFF)) * 1099511628211ull;
    }
    return h;
  };
  EXPECT_EQ(hash(portable_sin, -7.0, 7.0), 0xc3d82d7b26d722e3ull) << "sin";
  EXPECT_EQ(hash(portable_cos, -7.0, 7.0), 0x045c042da95e40deull) << "cos";
  EXPECT_EQ(hash(portable_atan, -30.0, 30.0), 0xaec4f07e5f5999e3ull) << "atan";
  EXPECT_EQ(hash(portable_acos, -1.0, 1.0), 0x5363957007c28c98ull) << "acos";
  EXPECT_EQ(hash(portable_log, 1e-12, 1.0), 0x875212e36d716a3dull) << "log";
  EXPECT_EQ(hash(portable_tanh, -20.0, 20.0), 0x32be5a6a7ab5bddbull) << "tanh";
  EXPECT_EQ(hash([](double x) { return portable_atan2(x, 0.3 - x); }, -2.0, 2.0), 0x01bf7750f766cafaull) << "atan2";
}

TEST(PortableSum, RunsInTheDocumentedFixedOrder) {
  // values whose sum depends on the order: 1e16 absorbs a 1 added after it, not before
  std::vector<double> a(11, 1.0);
  a[0] = 1e16;
  a[4] = -1e16;
  // partial sums by index mod 8: acc0 = 1e16 + 1 (index 8), acc4 = -1e16;
  // acc1 = 1 + 1 (9), acc2 = 1 + 1 (10), acc3 = acc5 = acc6 = acc7 = 1
  volatile double big = 1e16;
  const double acc0 = big + 1.0;
  const double expect = ((acc0 + -1e16) + (2.0 + 1.0)) + ((2.0 + 1.0) + (1.0 + 1.0));
  // the values are chosen so that the plain left-to-right order gives another sum
  double left_to_right = 0.0;
  for (double x : a) left_to_right += x;
  ASSERT_NE(expect, left_to_right);
  EXPECT_EQ(portable_sum(a.data(), 11), expect);
  EXPECT_EQ(portable_sum(a.data(), 0), 0.0);
  std::vector<double> b(11, 2.0);
  EXPECT_EQ(portable_dot(a.data(), b.data(), 11), 2.0 * expect);
}

}  // namespace
}  // namespace vrl::core
