#pragma once
// A model-based learner: it fits the decision-to-decision dynamics s' = A s + B u + c by least
// squares over every transition seen so far, and acts by the discrete LQR feedback of the fitted
// model (cost sum of |mu s|^2 + r (u / u_max)^2), with exploration noise until a trial reaches
// the time limit. The fit's sufficient statistics are its model: a transferred model carries the
// other task's transitions into the fit.

#include <array>
#include <cstdint>

#include "vrl/core/rng.h"
#include "vrl/learning/basis.h"

namespace vrl::learning {

/// Constant parameters of the model-based learner ([lqr] in the config).
struct LqrParams {
  int min_transitions = 20;  ///< transitions before the first fit; until then, random moves
  double ridge = 1e-6;       ///< Tikhonov weight of the least-squares fit (normalised units)
  double r = 1.0;            ///< weight of (u / u_max)^2 against |mu s|^2 in the LQR cost
  double explore = 0.1;      ///< exploration noise, in u_max, while not settled
};

/// Throws core::InputError naming the first parameter out of range.
void validate(const LqrParams& p);

/// The fit's sufficient statistics over features (mu s, u / u_max, 1) and targets mu s', and the
/// gains last computed: what the model file holds.
struct LqrModel {
  static constexpr int kFeatures = kStateDim + 2;
  std::array<double, kFeatures * kFeatures> gram{};        ///< sum of phi phi^T, row-major
  std::array<double, kFeatures * kStateDim> cross{};       ///< sum of phi (mu s')^T, row-major
  std::int64_t transitions = 0;
  State gains{};        ///< u / u_max = -sum_j k_j mu_j s_j (0 before the first fit)
  bool fitted = false;  ///< the gains come from a fit
  bool settled = false; ///< a trial with them reached the time limit: no exploration
};

/// The feedback of a model without exploration: u = clip(-sum k_j mu_j s_j, -1, 1) u_max + u_bias.
double lqr_action(const LqrModel& m, const State& mu, double u_max_m, double u_bias_m, const State& s);

class ModelLqr {
 public:
  ModelLqr(const LqrParams& params, const State& mu, double u_max_m, double u_bias_m, LqrModel initial);

  /// Refits the model and its gains on every transition so far.
  void begin_trial();
  double decide(const State& s, core::Rng& rng);
  /// The trial failed: its transitions go into the fit (the last, cut short, does not).
  void end_failure(const State& failing_state);
  void end_time_limit();
  void end_void();

  const LqrModel& model() const { return model_; }
  double exploration() const;

 private:
  void add(const State& s, double u, const State& next);
  void commit();
  void refit();

  LqrParams params_;
  State mu_;
  double u_max_m_, u_bias_m_;
  LqrModel model_;
  LqrModel trial_;  // this trial's transitions
  bool has_prev_ = false;
  State prev_s_{};
  double prev_u_ = 0.0;
};

}  // namespace vrl::learning
