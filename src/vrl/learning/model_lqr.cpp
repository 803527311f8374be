#include "vrl/learning/model_lqr.h"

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
  // Plain loops in a fixed order, not Eigen's kernels: with -ffp-contract=off they give the
  // same bits on every -march (Eigen's would use FMA where the build has it).
  double G[kF][kF], L[kF][kF] = {}, theta[kF][kS];
  for (int a = 0; a < kF; ++a) {
    for (int b = 0; b < kF; ++b) G[a][b] = model_.gram[a * kF + b];
    G[a][a] += params_.ridge * static_cast<double>(model_.transitions);
  }
  // G = L L^T (G is a Gram matrix plus a ridge: symmetric, and positive definite when the
  // transitions span the features); a non-positive pivot means they do not, and the fit waits
  for (int i = 0; i < kF; ++i) {
    for (int j = 0; j <= i; ++j) {
      double sum = G[i][j];
      for (int k = 0; k < j; ++k) sum -= L[i][k] * L[j][k];
      if (i == j) {
        if (!(sum > 0.0)) return;
        L[i][i] = std::sqrt(sum);
      } else {
        L[i][j] = sum / L[j][j];
      }
    }
  }
  for (int c = 0; c < kS; ++c) {
    double y[kF];
    for (int i = 0; i < kF; ++i) {
      double sum = model_.cross[i * kS + c];
      for (int k = 0; k < i; ++k) sum -= L[i][k] * y[k];
      y[i] = sum / L[i][i];
    }
    for (int i = kF - 1; i >= 0; --i) {
      double sum = y[i];
      for (int k = i + 1; k < kF; ++k) sum -= L[k][i] * theta[k][c];
      theta[i][c] = sum / L[i][i];
    }
  }
  // z' = A z + B v + c in the normalised state z = mu s and move v = u / u_max
  double A[kS][kS], B[kS];
  for (int i = 0; i < kS; ++i) {
    for (int j = 0; j < kS; ++j) A[i][j] = theta[j][i];
    B[i] = theta[kS][i];
  }
  // the discrete Riccati equation by iteration, Q = I, R = r
  double P[kS][kS] = {}, K[kS] = {};
  for (int i = 0; i < kS; ++i) P[i][i] = 1.0;
  for (int it = 0; it < 2000; ++it) {
    double PB[kS], PA[kS][kS];
    for (int i = 0; i < kS; ++i) {
      PB[i] = 0.0;
      for (int k = 0; k < kS; ++k) PB[i] += P[i][k] * B[k];
      for (int j = 0; j < kS; ++j) {
        PA[i][j] = 0.0;
        for (int k = 0; k < kS; ++k) PA[i][j] += P[i][k] * A[k][j];
      }
    }
    double denom = params_.r;
    for (int i = 0; i < kS; ++i) denom += B[i] * PB[i];
    // K = B^T P A / (r + B^T P B), P symmetric
    for (int j = 0; j < kS; ++j) {
      double sum = 0.0;
      for (int i = 0; i < kS; ++i) sum += PB[i] * A[i][j];
      K[j] = sum / denom;
    }
    // next = I + A^T P A - (A^T P B) K
    double next[kS][kS], change = 0.0, size = 0.0;
    for (int i = 0; i < kS; ++i) {
      double atpb = 0.0;
      for (int k = 0; k < kS; ++k) atpb += A[k][i] * PB[k];
      for (int j = 0; j < kS; ++j) {
        double atpa = 0.0;
        for (int k = 0; k < kS; ++k) atpa += A[k][i] * PA[k][j];
        next[i][j] = (i == j ? 1.0 : 0.0) + atpa - atpb * K[j];
      }
    }
    bool finite = true;
    for (int i = 0; i < kS; ++i) {
      for (int j = 0; j < kS; ++j) {
        const double sym = 0.5 * (next[i][j] + next[j][i]);
        change = std::max(change, std::abs(sym - P[i][j]));
        finite = finite && std::isfinite(sym);
        size = std::max(size, std::abs(sym));
      }
    }
    if (!finite) return;  // no stabilising feedback of this fit: keep the gains
    for (int i = 0; i < kS; ++i) {
      for (int j = 0; j < kS; ++j) P[i][j] = 0.5 * (next[i][j] + next[j][i]);
    }
    if (change <= 1e-10 * (1.0 + size)) break;
  }
  for (int j = 0; j < kS; ++j) {
    if (!std::isfinite(K[j])) return;
  }
  for (int j = 0; j < kS; ++j) model_.gains[j] = K[j];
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
