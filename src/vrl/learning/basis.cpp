#include "vrl/learning/basis.h"

#include <cmath>
#include <cstdint>
#include <limits>

#include "vrl/core/check.h"
#include "vrl/core/portable_math.h"

namespace vrl::learning {

void GaussianBasis::reserve(int capacity) {
  for (auto& d : scaled_) d.reserve(static_cast<std::size_t>(capacity));
  for (auto& d : raw_) d.reserve(static_cast<std::size_t>(capacity));
}

void GaussianBasis::add(const State& centre) {
  for (int j = 0; j < kStateDim; ++j) {
    scaled_[j].push_back(mu_[j] * centre[j]);
    raw_[j].push_back(centre[j]);
  }
}

State GaussianBasis::centre(int k) const {
  State c;
  for (int j = 0; j < kStateDim; ++j) c[j] = raw_[j][k];
  return c;
}

namespace {
// the loops, compiled for each instruction set (an internal function: clang's clones of an
// external one are not reachable from other files)
VRL_MULTIVERSION GaussianBasis::Eval evaluate_units(const double* c0, const double* c1, const double* c2,
                                                    const double* c3, const double z[4], int K, double* b) {
  const double z0 = z[0], z1 = z[1], z2 = z[2], z3 = z[3];
  // log-activations, then exponentiate relative to the largest one; every sum in a fixed order
  // and an exp of vrl's own, so the bits do not depend on the ISA (core/portable_math.h)
  for (int k = 0; k < K; ++k) {
    const double d0 = c0[k] - z0, d1 = c1[k] - z1, d2 = c2[k] - z2, d3 = c3[k] - z3;
    b[k] = -0.5 * (((d0 * d0 + d1 * d1) + d2 * d2) + d3 * d3);
  }
  // the largest, over eight lanes (a maximum does not depend on the order)
  double lane[8];
  for (double& l : lane) l = -std::numeric_limits<double>::infinity();
  int i = 0;
  for (; i + 8 <= K; i += 8) {
    for (int j = 0; j < 8; ++j) lane[j] = b[i + j] > lane[j] ? b[i + j] : lane[j];
  }
  for (; i < K; ++i) lane[0] = b[i] > lane[0] ? b[i] : lane[0];
  double top = lane[0];
  for (int j = 1; j < 8; ++j) top = lane[j] > top ? lane[j] : top;
  VRL_CHECK(std::isfinite(top));
  core::portable_exp_n(b, top, b, K);
  const double sum = core::portable_sum(b, K);  // >= 1: the largest term is exp(0)
  const double inv = 1.0 / sum;
  for (int k = 0; k < K; ++k) b[k] *= inv;
  const double max_a = core::portable_exp(top);
  return {max_a, max_a * sum};
}
}  // namespace

GaussianBasis::Eval GaussianBasis::evaluate(const State& s, double* b) const {
  const int K = size();
  if (K == 0) return {};
  VRL_CHECK(reinterpret_cast<std::uintptr_t>(b) % 64 == 0);
  const double z[4] = {mu_[0] * s[0], mu_[1] * s[1], mu_[2] * s[2], mu_[3] * s[3]};
  return evaluate_units(scaled_[0].data(), scaled_[1].data(), scaled_[2].data(), scaled_[3].data(), z, K, b);
}

}  // namespace vrl::learning
