#pragma once
// One seeded reset/step interface over every composition of robot, device and task.

#include <cmath>
#include <cstdint>
#include <string_view>

#include "vrl/core/check.h"
#include "vrl/core/rng.h"

namespace vrl::safety {
class CallMonitor;
}  // namespace vrl::safety

namespace vrl::envs {

/// What an environment throws when its own input is bad and the run cannot be a run (a record
/// that the learner parts from): unlike a fault of the hardware, which ends the run with its
/// files whole, experiment::run_learning lets it through to the caller.
class BadInput : public core::InputError {
 public:
  using core::InputError::InputError;
};

/// What the learner is given: the estimated state, never a simulator's hidden truth.
struct Observation {
  double theta_rad = 0.0;
  double theta_dot_rad_s = 0.0;
  double x_m = 0.0;
  double x_dot_m_s = 0.0;
};

/// One control period, for traces and the live view.
struct ControlSample {
  double t_s = 0.0;          ///< time since the trial started
  double x_command_m = 0.0;  ///< set point sent to the arm
  double x_measured_m = 0.0; ///< hand position as measured
  double theta_rad = 0.0;    ///< pendulum angle as the learner sees it
};

/// Receives every control period while a decision executes. Must not block.
class ControlObserver {
 public:
  virtual ~ControlObserver() = default;
  virtual void on_control_step(const ControlSample& sample) = 0;
};

/// Why a decision's execution stopped.
enum class StepStatus {
  kRunning,  ///< the decision period elapsed inside the region
  kFailed,   ///< the pendulum or the hand left the failure region
  kFault,    ///< a sensor or the arm became unusable; the trial is void, nothing is learned
};

struct StepResult {
  StepStatus status = StepStatus::kRunning;
  int control_steps = 0;  ///< control periods executed (fewer than a full decision on failure)
  Observation obs;        ///< the state at the end (the failing state on failure)
};

/// Timing shared by every environment. The physics step divides the control period and the
/// control period divides the decision period, exactly.
struct TimingParams {
  double physics_dt_s = 0.001;   ///< MuJoCo step where physics is simulated
  double control_dt_s = 0.02;    ///< set-point period, and the step of eq. (1)
  double decision_dt_s = 0.1;    ///< one learner decision (one point-to-point move)
};

/// Throws core::InputError when the periods do not divide exactly.
void validate(const TimingParams& t);

/// Why a decision must not reach the arm: the measurement it was made from is invalid, or the
/// action is not finite. Null when it may. Every environment asks this before it moves, so that
/// a robot command is never made from stale or invalid data.
inline const char* refuse_decision(bool measurement_valid, double u_m) {
  if (!measurement_valid) return "measurement invalid before the decision";
  if (!std::isfinite(u_m)) return "action is not finite";
  return nullptr;
}

/// A learning environment. The time limit is the caller's: the environment only reports
/// failures, so that a time-limit end is never mistaken for one.
class Env {
 public:
  virtual ~Env() = default;
  virtual std::string_view name() const = 0;
  /// Starts a trial: theta ~ N(0, theta0_std), theta_dot = 0, hand at rest at x = 0.
  virtual Observation reset(core::Rng& rng) = 0;
  /// Executes one decision: a move of u_m from the hand's current target.
  virtual StepResult step(double u_m, core::Rng& rng) = 0;
  virtual int control_steps_per_decision() const = 0;
  virtual double control_dt_s() const = 0;
  /// Why the last step() ended with kFault (a sensor, the arm or a link); empty otherwise.
  virtual std::string_view fault() const = 0;
  void set_observer(ControlObserver* observer) { observer_ = observer; }
  ControlObserver* observer() const { return observer_; }

  // What the safety supervisor (safety/supervisor.h) needs of an environment; the defaults are
  // those of an environment without hardware.

  /// The run's normal end: every piece of hardware deactivated, once, before anything is
  /// destroyed.
  virtual void shutdown() {}
  /// A fault of the run (an exception, a signal, a hung call): every piece e-stopped, once. It
  /// may be called from another thread while a call of the environment hangs.
  virtual void estop(std::string_view /*reason*/) {}
  /// Why a safety stop latched (the hardware left its limits): the run must end, and recovery
  /// is a new run. Empty while none did.
  virtual std::string_view safety_stop() const { return {}; }
  /// Control periods that began late on a wall-clock plant, over the environment's life.
  virtual std::int64_t late_periods() const { return 0; }
  /// Whether it keeps the wall clock's pace (trials.csv then counts late periods per trial).
  virtual bool paced() const { return false; }
  /// Whether it runs code vrl does not own (a lab's hardware) whose calls may hang: a watched
  /// run (envs::WatchedEnv) then runs it on a driver thread under a watchdog.
  virtual bool needs_watchdog() const { return true; }
  /// The monitor of its hardware calls, which the watchdog reads to name a hung call (may be
  /// null: the watchdog then times the whole reset or step).
  virtual safety::CallMonitor* call_monitor() { return nullptr; }
  /// Whether the observation is a model's exact state rather than a measurement: a pole held
  /// still may then repeat its angle to the last bit, which from a sensor means it froze.
  virtual bool exact_state() const { return false; }
  /// Whose code runs the hardware, for messages ("hardware plugin 'NAME'"); empty for vrl's own.
  virtual std::string_view origin() const { return {}; }

 protected:
  ControlObserver* observer_ = nullptr;
};

}  // namespace vrl::envs
