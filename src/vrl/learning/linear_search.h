#pragma once
// A random search over linear feedback gains (after Mania, Guy and Recht 2018, in its simplest
// one-point form), a learner to set beside the paper's: each trial runs the policy
//   u = u_max * clip(sum_j k_j mu_j s_j, -1, 1) + u_bias
// with the gains k perturbed by sigma * N(0, I), and keeps the perturbed gains when the trial
// held the pole at least as long as the best so far. A trial that reaches the time limit
// stops the search: the next trials run the kept gains as they are, until one fails.

#include <array>

#include "vrl/core/rng.h"
#include "vrl/learning/basis.h"

namespace vrl::learning {

struct Decision;

/// Constant parameters of the linear learner ([linear] in the config).
struct LinearParams {
  double sigma0 = 0.5;      ///< first perturbation size, in units of the normalised gains
  double sigma_min = 0.1;   ///< the search's smallest perturbation
  double sigma_max = 2.0;   ///< and its largest
  double grow = 1.5;        ///< sigma's factor after a trial that kept its gains
  double shrink = 0.9;      ///< and after one that did not (1/5th-rule-like adaptation)
  /// The best hold's factor after a trial that did not beat it: a lucky start (the initial
  /// angle is random) does not stop the search for good.
  double forget = 0.9;
};

/// Throws core::InputError naming the first parameter out of range.
void validate(const LinearParams& p);

/// The policy and the search's state: what the linear learner's model file holds.
struct LinearPolicy {
  State gains{};        ///< k_j of the normalised state mu_j s_j
  double sigma = 0.0;   ///< the next perturbation's size (0: not yet set; sigma0 then)
  int best_steps = -1;  ///< decisions the kept gains held in their best trial (-1: none yet)
  bool settled = false; ///< the kept gains reached the time limit: no perturbation
};

/// u for state s: the linear policy without perturbation.
double linear_action(const LinearPolicy& p, const State& mu, double u_max_m, double u_bias_m, const State& s);

class LinearSearch {
 public:
  /// `mu` normalises the state (the actor-critic's learner.mu_*), `u_max_m` and `u_bias_m` as
  /// the actor-critic's.
  LinearSearch(const LinearParams& params, const State& mu, double u_max_m, double u_bias_m, LinearPolicy initial);

  /// Starts a trial; its gains are drawn at its first decision.
  void begin_trial();
  /// The move for s under this trial's gains (drawn from `rng` at the trial's first decision).
  double decide(const State& s, core::Rng& rng);
  /// Ends the trial, which failed or reached the time limit: keeps or drops its gains. The
  /// failing state is not used (the same calls as ModelLqr's).
  void end_failure(const State& /*failing_state*/) { end_trial(false); }
  void end_time_limit() { end_trial(true); }
  /// A void trial: its gains are neither kept nor dropped.
  void end_void() { begin_trial(); }

  const LinearPolicy& model() const { return policy_; }
  double sigma() const { return policy_.sigma; }
  /// The perturbation of the trial's gains (0 once they settled).
  double exploration() const { return policy_.settled ? 0.0 : policy_.sigma; }

 private:
  void end_trial(bool time_limit);

  LinearParams params_;
  State mu_;
  double u_max_m_, u_bias_m_;
  LinearPolicy policy_;
  State trial_gains_{};
  int steps_ = 0;
  bool drawn_ = false;
};

}  // namespace vrl::learning
