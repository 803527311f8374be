#include "vrl/learning/basis.h"

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "vrl/core/check.h"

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

GaussianBasis::Eval GaussianBasis::evaluate(const State& s, double* b) const {
  const Eigen::Index K = size();
  if (K == 0) return {};
  static_assert(EIGEN_MAX_ALIGN_BYTES <= 64);
  VRL_CHECK(reinterpret_cast<std::uintptr_t>(b) % 64 == 0);
  using Arr = Eigen::Map<Eigen::ArrayXd, Eigen::AlignedMax>;
  using CArr = Eigen::Map<const Eigen::ArrayXd, Eigen::AlignedMax>;
  Arr out(b, K);
  const CArr c0(scaled_[0].data(), K), c1(scaled_[1].data(), K), c2(scaled_[2].data(), K),
      c3(scaled_[3].data(), K);
  const double z0 = mu_[0] * s[0], z1 = mu_[1] * s[1], z2 = mu_[2] * s[2], z3 = mu_[3] * s[3];
  // log-activations, then exponentiate relative to the largest one
  out = -0.5 * ((c0 - z0).square() + (c1 - z1).square() + (c2 - z2).square() + (c3 - z3).square());
  const double top = out.maxCoeff();
  VRL_CHECK(std::isfinite(top));
  out = (out - top).exp();
  const double sum = out.sum();  // >= 1: the largest term is exp(0)
  out *= 1.0 / sum;
  const double max_a = std::exp(top);
  return {max_a, max_a * sum};
}

}  // namespace vrl::learning
