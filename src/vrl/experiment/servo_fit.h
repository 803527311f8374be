#pragma once
// vrl fit-servo: a simulation of the user's own arm. From a run's trace.csv (the set points the
// arm was sent and where its hand was measured, every control period) it fits the servo's
// closed-loop bandwidth, damping ratio and command delay: it simulates the stand-in's servo
// (physics/servo_model.h) on the recorded set points, measures the simulated hand as the run
// measured the real one (the run's device or tracker and estimator, without their noise), and
// minimises the squared error to the measured hand. The run's config.toml gives what is held
// fixed. The result is a config fragment for vrl learn --config.
//
// Why the measurement is simulated too: x_measured_m is an estimator's line fit, not the hand.
// Its lag and curvature bias are tens of micrometres, as large as what a stiff servo leaves in
// the trace at the set-point instants; fitted against the hand itself, the stand-in's 30 Hz,
// 0.8 servo came out with a damping ratio of 0.64.

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "vrl/experiment/config.h"
#include "vrl/physics/arm_world.h"
#include "vrl/physics/servo_model.h"

namespace vrl::experiment {

/// The fit's search ranges and what a trace must hold to be fitted.
struct ServoFitOptions {
  double bandwidth_min_hz = 0.5;
  /// 0: the largest the run's physics step allows (physics::validate: 0.05 / timing.physics_dt_s).
  double bandwidth_max_hz = 0.0;
  double damping_min = 0.05;
  double damping_max = 4.0;
  /// The delay is searched in whole physics steps from 0 up to this.
  double delay_max_s = 0.1;
  /// Control periods the fit needs at least (50: one second at 20 ms).
  int min_samples = 50;
  /// A commanded hand range below this has no motion to fit.
  double min_motion_m = 0.002;
};

/// Throws core::InputError naming the first bad field.
void validate(const ServoFitOptions& o);

/// A run's arm as recorded: the set points it was sent and the hand measured after each.
struct ServoTrace {
  Config config;  ///< the run's: timing, the servo settings held fixed, the sensors and estimators
  double x0_m = 0.0;                           ///< the hand rests here when the trial starts
  std::vector<physics::HandCommand> commands;  ///< one per control period, issued at its start
  std::vector<double> measured_m;  ///< trace.csv's x_measured_m at the end of each command's period
};

/// Reads run_dir's config.toml (through load_config) and trace.csv. The environments send each
/// set point with the velocity that reaches the next one, so the last row, whose successor is
/// not recorded, only ends the commands. Throws core::InputError naming the file and the
/// problem: a missing file, a garbled row, times that are not one trial's consecutive control
/// periods, fewer than o.min_samples periods, no motion, or a run on the ideal arm (sim).
ServoTrace read_servo_trace(const std::filesystem::path& run_dir, const ServoFitOptions& o);

struct ServoFit {
  physics::ServoParams servo;  ///< the fixed settings with the three fitted ones
  int delay_steps = 0;         ///< command_delay_s in physics steps
  double rms_residual_m = 0.0; ///< model against measured hand, over the samples
  int samples = 0;
  int simulations = 0;         ///< model runs the search took
  /// Standard errors of bandwidth and damping relative to their values, and their correlation,
  /// from the curvature of the fit and the residual's variance. Model error is not in them. A
  /// stiff servo gives large, strongly correlated errors: its trace fixes about the ratio of
  /// bandwidth to damping (the slow pole), little else. NaN where the curvature is singular.
  double bandwidth_rel_sd = std::numeric_limits<double>::quiet_NaN();
  double damping_rel_sd = std::numeric_limits<double>::quiet_NaN();
  double correlation = std::numeric_limits<double>::quiet_NaN();
  /// The fitted values that ended on a bound of the search, e.g. "servo.bandwidth_hz (upper
  /// bound 50 Hz)": the truth may lie beyond it.
  std::vector<std::string> at_bounds;
};

/// The fit: a coarse grid over bandwidth and damping at every whole-step delay (on the first
/// 10 s of the trace), Levenberg-Marquardt over bandwidth and damping (in logarithms) on the
/// whole trace from the best cells of the three best delays, then the delay stepped from the
/// best one while that improves.
/// Throws core::InputError for bad options or a run on the ideal arm.
ServoFit fit_servo(const ServoTrace& trace, const ServoFitOptions& o = {});

/// The RMS residual of `servo` on the trace, as fit_servo measures it (the simulated measurement
/// against x_measured_m): what the fit minimises, for comparing a fit with another servo.
double servo_residual_m(const ServoTrace& trace, const physics::ServoParams& servo);

/// The config fragment: [servo] with the fitted and the fixed settings, commented with where
/// they come from. load_config reads it.
std::string servo_fit_toml(const ServoFit& fit, const ServoTrace& trace, const std::string& source);

}  // namespace vrl::experiment
