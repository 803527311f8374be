#include "vrl/learning/basis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "vrl/core/rng.h"

namespace vrl::learning {
namespace {

const State kMu{50, 10, 50, 20};

TEST(Basis, NormalizedBasisSumsToOne) {
  GaussianBasis g(kMu);
  core::Rng rng(1);
  for (int k = 0; k < 50; ++k) g.add({0.1 * rng.normal(), rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()});
  AlignedVector b(50);
  for (int t = 0; t < 20; ++t) {
    g.evaluate({0.1 * rng.normal(), rng.normal(), 0.05 * rng.normal(), 0.1 * rng.normal()}, b.data());
    EXPECT_NEAR(std::accumulate(b.begin(), b.end(), 0.0), 1.0, 1e-12);
  }
}

TEST(Basis, ActivationMatchesClosedForm) {
  GaussianBasis g(kMu);
  g.add({0.0, 0.0, 0.0, 0.0});
  g.add({0.02, 0.0, 0.0, 0.0});  // one metric unit away in theta
  AlignedVector b(2);
  const auto e = g.evaluate({0.02, 0.0, 0.0, 0.0}, b.data());
  EXPECT_DOUBLE_EQ(e.max_activation, 1.0);
  EXPECT_NEAR(e.activation_sum, 1.0 + std::exp(-0.5), 1e-15);
  EXPECT_NEAR(b[0], std::exp(-0.5) / (1 + std::exp(-0.5)), 1e-15);
}

TEST(Basis, SafeFarFromEveryCentre) {
  GaussianBasis g(kMu);
  g.add({0.0, 0.0, 0.0, 0.0});
  g.add({0.1, 0.0, 0.0, 0.0});
  AlignedVector b(2);
  // exp(-0.5 * (50*10)^2) underflows to 0 for every unit; b must still be well defined
  const auto e = g.evaluate({10.0, 0.0, 0.0, 0.0}, b.data());
  EXPECT_EQ(e.max_activation, 0.0);
  EXPECT_TRUE(std::isfinite(b[0]) && std::isfinite(b[1]));
  EXPECT_NEAR(b[0] + b[1], 1.0, 1e-15);
  EXPECT_GT(b[1], 0.99);  // the nearer centre takes the state
}

TEST(Basis, EmptyBasisEvaluatesToNothing) {
  GaussianBasis g(kMu);
  const auto e = g.evaluate({0, 0, 0, 0}, nullptr);
  EXPECT_EQ(e.max_activation, 0.0);
}

}  // namespace
}  // namespace vrl::learning
