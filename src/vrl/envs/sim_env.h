#pragma once
// The `sim` composition: the ideal robot and eq. (1), the paper's computer simulation.

#include <cstdint>
#include <string>

#include "vrl/envs/env.h"
#include "vrl/robot/arm.h"
#include "vrl/robot/min_jerk.h"
#include "vrl/tasks/pendulum.h"

namespace vrl::envs {

/// How the hand acceleration of one control period enters eq. (1).
enum class AccelSampling {
  kMean,   ///< the velocity change over the period divided by it (exact impulse)
  kStart,  ///< the planned acceleration at the start of the period
};

/// "mean" or "start", the setting task.accel_sampling.
std::string_view to_string(AccelSampling s);
/// Parses task.accel_sampling; throws core::InputError for an unknown name.
void from_string(std::string_view text, AccelSampling& out);

/// Parameters of the task shared by the sim and virtual compositions.
struct TaskParams {
  tasks::PendulumParams pendulum;
  tasks::FailureRegion failure;
  robot::PlannerParams planner;
  double theta0_std_deg = 1.0;       ///< initial angle spread
  AccelSampling accel_sampling = AccelSampling::kMean;
};

void validate(const TaskParams& p, const TimingParams& t);

class SimEnv final : public Env {
 public:
  /// Throws core::InputError for inconsistent parameters.
  SimEnv(const TaskParams& task, const TimingParams& timing);

  std::string_view name() const override { return "sim"; }
  Observation reset(core::Rng& rng) override;
  StepResult step(double u_m, core::Rng& rng) override;
  int control_steps_per_decision() const override { return steps_per_decision_; }
  double control_dt_s() const override { return timing_.control_dt_s; }
  /// The ideal robot and eq. (1) have no sensors to fail.
  std::string_view fault() const override { return {}; }
  /// vrl's own code, which does not hang.
  bool needs_watchdog() const override { return false; }
  /// Its observation is eq. (1)'s exact state: a pole a controller holds still comes to rest.
  bool exact_state() const override { return true; }

 private:
  Observation observe() const;

  TaskParams task_;
  TimingParams timing_;
  int steps_per_decision_;
  robot::IdealArm arm_;
  robot::HandPlanner plan_;
  double t_s_ = 0.0;
  std::uint64_t seq_ = 0;
  tasks::PendulumState pendulum_;
};

}  // namespace vrl::envs
