#include "vrl/learning/linear_search.h"

#include <algorithm>
#include <cmath>

#include "vrl/core/config.h"

namespace vrl::learning {

void validate(const LinearParams& p) {
  core::require(p.sigma_min > 0.0 && p.sigma_min <= 100.0, "linear.sigma_min", "in (0, 100]", p.sigma_min);
  core::require(p.sigma_max >= p.sigma_min && p.sigma_max <= 100.0, "linear.sigma_max",
                "in [linear.sigma_min, 100]", p.sigma_max);
  core::require(p.sigma0 >= p.sigma_min && p.sigma0 <= p.sigma_max, "linear.sigma0",
                "in [linear.sigma_min, linear.sigma_max]", p.sigma0);
  core::require(p.grow >= 1.0 && p.grow <= 10.0, "linear.grow", "in [1, 10]", p.grow);
  core::require(p.shrink > 0.0 && p.shrink <= 1.0, "linear.shrink", "in (0, 1]", p.shrink);
  core::require(p.forget > 0.0 && p.forget <= 1.0, "linear.forget", "in (0, 1]", p.forget);
}

namespace {
double policy_u(const State& k, const State& mu, double u_max_m, double u_bias_m, const State& s) {
  double z = 0.0;
  for (int j = 0; j < kStateDim; ++j) z += k[j] * (mu[j] * s[j]);
  return u_max_m * std::clamp(z, -1.0, 1.0) + u_bias_m;
}
}  // namespace

double linear_action(const LinearPolicy& p, const State& mu, double u_max_m, double u_bias_m, const State& s) {
  return policy_u(p.gains, mu, u_max_m, u_bias_m, s);
}

LinearSearch::LinearSearch(const LinearParams& params, const State& mu, double u_max_m, double u_bias_m,
                           LinearPolicy initial)
    : params_(params), mu_(mu), u_max_m_(u_max_m), u_bias_m_(u_bias_m), policy_(initial) {
  if (!(policy_.sigma > 0.0)) policy_.sigma = params_.sigma0;
  policy_.sigma = std::clamp(policy_.sigma, params_.sigma_min, params_.sigma_max);
}

void LinearSearch::begin_trial() {
  steps_ = 0;
  drawn_ = false;
}

double LinearSearch::decide(const State& s, core::Rng& rng) {
  if (!drawn_) {
    trial_gains_ = policy_.gains;
    // settled gains run as they are; a search perturbs every gain
    if (!policy_.settled) {
      for (auto& k : trial_gains_) k += policy_.sigma * rng.normal();
    }
    drawn_ = true;
  }
  ++steps_;
  return policy_u(trial_gains_, mu_, u_max_m_, u_bias_m_, s);
}

void LinearSearch::end_trial(bool time_limit) {
  if (!drawn_) return;  // a trial without a decision tells nothing
  if (policy_.settled) {
    // the kept gains failed: search again from them, their best now this trial's
    if (!time_limit) {
      policy_.settled = false;
      policy_.best_steps = steps_;
    }
    return;
  }
  if (time_limit || steps_ >= policy_.best_steps) {
    policy_.gains = trial_gains_;
    policy_.best_steps = steps_;
    policy_.sigma = std::min(params_.sigma_max, policy_.sigma * params_.grow);
    policy_.settled = time_limit;
  } else {
    policy_.sigma = std::max(params_.sigma_min, policy_.sigma * params_.shrink);
    policy_.best_steps = static_cast<int>(std::floor(policy_.best_steps * params_.forget));
  }
}

}  // namespace vrl::learning
