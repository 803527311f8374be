#include "vrl/core/portable_math.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "vrl/core/rng.h"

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
