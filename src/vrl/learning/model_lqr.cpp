#include "vrl/learning/model_lqr.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "vrl/core/config.h"

namespace vrl::learning {

void validate(const LqrParams& p) {
  core::require(p.min_transitions >= 6 && p.min_transitions <= 1000000, "lqr.min_transitions", "in [6, 1e6]",
                p.min_transitions);
  core::require(p.ridge >= 0.0 && p.ridge <= 1e6, "lqr.ridge", "in [0, 1e6]", p.ridge);
  core::require(p.r > 0.0 && p.r <= 1e6, "lqr.r", "in (0, 1e6]", p.r);
  core::require(p.explore >= 0.0 && p.explore <= 1.0, "lqr.explore", "in [0, 1]", p.explore);
}

namespace {
constexpr int kF = LqrModel::kFeatures;
constexpr int kS = kStateDim;

double feedback(const State& k, const State& mu, const State& s) {
  double z = 0.0;
  for (int j = 0; j < kS; ++j) z -= k[j] * (mu[j] * s[j]);
  return std::clamp(z, -1.0, 1.0);
}
}  // namespace

double lqr_action(const LqrModel& m, const State& mu, double u_max_m, double u_bias_m, const State& s) {
  return u_max_m * feedback(m.gains, mu, s) + u_bias_m;
}

ModelLqr::ModelLqr(const LqrParams& params, const State& mu, double u_max_m, double u_bias_m, LqrModel initial)
    : params_(params), mu_(mu), u_max_m_(u_max_m), u_bias_m_(u_bias_m), model_(initial) {}

double ModelLqr::exploration() const { return model_.settled ? 0.0 : (model_.fitted ? params_.explore : 1.0); }

void ModelLqr::add(const State& s, double u, const State& next) {
  // the trial's own, committed when it ends: a void trial teaches nothing
  auto& m = trial_;
  std::array<double, kF> phi{};
  for (int j = 0; j < kS; ++j) phi[j] = mu_[j] * s[j];
  phi[kS] = (u - u_bias_m_) / u_max_m_;
  phi[kS + 1] = 1.0;
  for (int a = 0; a < kF; ++a) {
    for (int b = 0; b < kF; ++b) m.gram[a * kF + b] += phi[a] * phi[b];
    for (int j = 0; j < kS; ++j) m.cross[a * kS + j] += phi[a] * (mu_[j] * next[j]);
  }
  ++m.transitions;
}

void ModelLqr::commit() {
  for (std::size_t i = 0; i < trial_.gram.size(); ++i) model_.gram[i] += trial_.gram[i];
  for (std::size_t i = 0; i < trial_.cross.size(); ++i) model_.cross[i] += trial_.cross[i];
  model_.transitions += trial_.transitions;
  trial_ = {};
}

void ModelLqr::refit() {
  if (model_.transitions < params_.min_transitions) return;
  Eigen::Matrix<double, kF, kF> G;
  Eigen::Matrix<double, kF, kS> H;
  for (int a = 0; a < kF; ++a) {
    for (int b = 0; b < kF; ++b) G(a, b) = model_.gram[a * kF + b];
    for (int j = 0; j < kS; ++j) H(a, j) = model_.cross[a * kS + j];
  }
  G.diagonal().array() += params_.ridge * static_cast<double>(model_.transitions);
  const Eigen::Matrix<double, kF, kS> theta = G.ldlt().solve(H);
  // z' = A z + B v + c in the normalised state z = mu s and move v = u / u_max
  const Eigen::Matrix<double, kS, kS> A = theta.topRows<kS>().transpose();
  const Eigen::Matrix<double, kS, 1> B = theta.row(kS).transpose();
  // the discrete Riccati equation by iteration, Q = I, R = r
  Eigen::Matrix<double, kS, kS> P = Eigen::Matrix<double, kS, kS>::Identity();
  Eigen::Matrix<double, 1, kS> K = Eigen::Matrix<double, 1, kS>::Zero();
  for (int it = 0; it < 2000; ++it) {
    const double denom = params_.r + (B.transpose() * P * B)(0, 0);
    K = (B.transpose() * P * A) / denom;
    const Eigen::Matrix<double, kS, kS> next =
        Eigen::Matrix<double, kS, kS>::Identity() + A.transpose() * P * A - A.transpose() * P * B * K;
    const double change = (next - P).cwiseAbs().maxCoeff();
    P = 0.5 * (next + next.transpose());
    if (!P.allFinite()) return;  // no stabilising feedback of this fit: keep the gains
    if (change <= 1e-10 * (1.0 + P.cwiseAbs().maxCoeff())) break;
  }
  if (!K.allFinite()) return;
  for (int j = 0; j < kS; ++j) model_.gains[j] = K(0, j);
  model_.fitted = true;
}

void ModelLqr::begin_trial() {
  has_prev_ = false;
  trial_ = {};
  if (!model_.settled) refit();
}

double ModelLqr::decide(const State& s, core::Rng& rng) {
  if (has_prev_) add(prev_s_, prev_u_, s);
  double v = model_.fitted ? feedback(model_.gains, mu_, s) : 0.0;
  if (!model_.settled) v += exploration() * rng.normal();
  v = std::clamp(v, -1.0, 1.0);
  const double u = u_max_m_ * v + u_bias_m_;
  has_prev_ = true;
  prev_s_ = s;
  prev_u_ = u;
  return u;
}

void ModelLqr::end_failure(const State& /*failing_state*/) {
  // the failing state is where the region was left, part of the way through the decision: no
  // transition of one decision period, which would bias the fit
  has_prev_ = false;
  commit();
  model_.settled = false;
}

void ModelLqr::end_time_limit() {
  has_prev_ = false;
  commit();
  if (model_.fitted) model_.settled = true;
}

void ModelLqr::end_void() {
  has_prev_ = false;
  trial_ = {};
}

}  // namespace vrl::learning
