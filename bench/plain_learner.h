#pragma once
// The paper's learner (eqs. 2-11) written plainly, as one would without vrl: the baseline of
// BM_LearnerLoop (issue 26). The same maths and the same choices as vrl's defaults
// (learning::ActorCritic with trace_timing "previous", actor_trace "noise", failure_value
// "zero", sigmoid "tanh"), in the most direct form: an array of centres, one std::exp per unit,
// a plain division by the activations' sum, std::tanh. Its bits are not vrl's (vrl's exp and
// sums are its own, in a fixed order); its run is the same learner's, step for step in kind.

#include <algorithm>
#include <cmath>
#include <vector>

#include "vrl/core/rng.h"
#include "vrl/learning/actor_critic.h"

namespace vrl::bench {

class PlainLearner {
 public:
  using State = learning::State;

  explicit PlainLearner(const learning::LearnerParams& p) : p_(p) {}

  void begin_trial() {
    std::fill(ec_.begin(), ec_.end(), 0.0);
    std::fill(ea_.begin(), ea_.end(), 0.0);
    has_prev_ = false;
    noise_prev_ = 0.0;
  }

  double decide(const State& s, double reward, core::Rng& rng) {
    evaluate(s);
    double v = dot(v_);
    if (has_prev_) {
      const double delta = reward + p_.gamma * v - v_prev_;
      if (allocate_at_previous(delta)) evaluate(s);
      learn(delta);
      v = dot(v_);
    }
    const double sigma = std::min(p_.sigma_max, std::max(0.0, -v));
    const double noise = sigma * rng.normal();
    const double u = p_.u_max_m * std::tanh(dot(w_) + noise) + p_.u_bias_m;
    for (std::size_t k = 0; k < b_.size(); ++k) {
      ec_[k] = rule(ec_[k], b_[k], 1.0);
      ea_[k] = rule(ea_[k], b_[k], noise);
    }
    has_prev_ = true;
    s_prev_ = s;
    v_prev_ = v;
    max_a_prev_ = max_a_;
    sum_a_prev_ = sum_a_;
    noise_prev_ = noise;
    return u;
  }

  void end_failure(double reward) {
    if (!has_prev_) return;
    const double delta = reward - v_prev_;
    allocate_at_previous(delta);
    learn(delta);
    has_prev_ = false;
  }

  std::size_t units() const { return centres_.size(); }

 private:
  void evaluate(const State& s) {
    const std::size_t K = centres_.size();
    b_.resize(K);
    sum_a_ = 0.0;
    max_a_ = 0.0;
    for (std::size_t k = 0; k < K; ++k) {
      double q = 0.0;
      for (int j = 0; j < learning::kStateDim; ++j) {
        const double d = p_.mu[j] * (s[j] - centres_[k][j]);
        q += d * d;
      }
      b_[k] = std::exp(-0.5 * q);
      sum_a_ += b_[k];
      max_a_ = std::max(max_a_, b_[k]);
    }
    // far from every unit all activations underflow: no basis there
    for (std::size_t k = 0; k < K; ++k) b_[k] = sum_a_ > 0.0 ? b_[k] / sum_a_ : 0.0;
  }
  double dot(const std::vector<double>& w) const {
    double x = 0.0;
    for (std::size_t k = 0; k < b_.size(); ++k) x += w[k] * b_[k];
    return x;
  }
  double rule(double trace, double b, double scale) const {
    return b >= p_.trace_threshold ? scale : p_.lambda * trace + scale * b;
  }
  bool allocate_at_previous(double delta) {
    if (std::abs(delta) <= p_.e_max || max_a_prev_ >= p_.a_min ||
        centres_.size() >= static_cast<std::size_t>(p_.max_units)) {
      return false;
    }
    centres_.push_back(s_prev_);
    v_.push_back(0.0);
    w_.push_back(0.0);
    const double bk = 1.0 / (1.0 + sum_a_prev_);
    ec_.push_back(rule(0.0, bk, 1.0));
    ea_.push_back(rule(0.0, bk, noise_prev_));
    return true;
  }
  void learn(double delta) {
    for (std::size_t k = 0; k < v_.size(); ++k) v_[k] += p_.beta * delta * ec_[k];
    for (std::size_t k = 0; k < w_.size(); ++k) w_[k] += p_.alpha * delta * ea_[k];
  }

  learning::LearnerParams p_;
  std::vector<State> centres_;
  std::vector<double> v_, w_, ec_, ea_, b_;
  bool has_prev_ = false;
  State s_prev_{};
  double v_prev_ = 0.0, max_a_ = 0.0, sum_a_ = 0.0, max_a_prev_ = 0.0, sum_a_prev_ = 0.0, noise_prev_ = 0.0;
};

}  // namespace vrl::bench
