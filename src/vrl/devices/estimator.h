#pragma once
// State estimators between the devices and the learner: the learner sees theta, theta_dot,
// x, x_dot computed from measurements, never the simulator's truth.
//
// Angle convention (shared with the simulator): theta > 0 when the pole top leans towards -x,
//   theta = atan2(-(tip_x - hinge_x), tip_z - hinge_z),
// with the hand marker at the hinge and the hand moving along world x.

#include <cstdint>

#include "vrl/devices/input_device.h"
#include "vrl/devices/ring_buffer.h"
#include "vrl/devices/tracker.h"

namespace vrl::devices {

// ---------------------------------------------------------------------------------------
// Hand estimator
// ---------------------------------------------------------------------------------------

/// Parameters of HandEstimator.
struct HandEstimatorParams {
  double timeout_s = 0.1;           ///< stale() after no valid reading for longer than this (s), > 0.
  double velocity_smoothing = 0.0;  ///< First-order low-pass factor on x_dot, in [0, 1); 0 = none.
  double accel_smoothing = 0.5;     ///< First-order low-pass factor on x_ddot, in [0, 1); 0 = none.
};

/// Throws core::InputError naming the bad field ("hand_estimator.timeout_s must be > 0 ...").
void validate(const HandEstimatorParams& p);

/// Lists the fields for core::TomlReader / core::TomlWriter under "hand_estimator.".
template <class V>
void visit(V& v, HandEstimatorParams& p) {
  v("hand_estimator.timeout_s", p.timeout_s, "s");
  v("hand_estimator.velocity_smoothing", p.velocity_smoothing, "low-pass factor, [0, 1)");
  v("hand_estimator.accel_smoothing", p.accel_smoothing, "low-pass factor, [0, 1)");
}

/// Output of HandEstimator.
struct HandEstimate {
  double x_m = 0.0;
  double x_dot_m_s = 0.0;
  double x_ddot_m_s2 = 0.0;
  double t_s = 0.0;    ///< Time the estimate refers to (the `now_s` passed to estimate()).
  bool valid = false;  ///< True after three valid readings and while not stale.
};

/// Estimates the hand position, velocity and acceleration from position readings taken at
/// the control period (20 ms in the paper).
///
/// Method: x is the newest reading; x_dot is the backward difference of the last two readings
/// and x_ddot the difference of the last two such velocities, each optionally passed through
/// y <- s * y + (1 - s) * raw. Differences use the readings' own times, so missing readings
/// just lengthen the step.
///
/// Delay at a steady step dt: the backward difference is the velocity at dt / 2 before the
/// newest reading and the second difference the acceleration at dt before it; the low-pass
/// adds s / (1 - s) * dt. With dt = 20 ms and the defaults: x_dot lags 10 ms and x_ddot lags
/// 20 + 20 = 40 ms, on top of the device latency. estimate(now) extrapolates x (not x_dot or
/// x_ddot) from the newest reading to `now`.
///
/// Noise: with reading noise sigma, x_dot noise is sqrt(2) sigma / dt and raw x_ddot noise
/// sqrt(6) sigma / dt^2 (about 1.5 mm/s and 0.13 m/s^2 for the default haptic device at
/// 20 ms), which is why x_ddot is smoothed by default.
///
/// After a gap longer than timeout_s the history is dropped and the estimator restarts, so
/// a long gap never turns into a velocity. No allocation.
class HandEstimator {
 public:
  /// Validates `params` (throws core::InputError).
  explicit HandEstimator(const HandEstimatorParams& params);

  /// Forgets every reading.
  void reset();

  /// Feeds one reading at time `t_s` (both the reading's time and the current time). Call it
  /// every control period, with valid = false when there is no usable reading. A valid
  /// reading not newer than the previous valid one is ignored.
  void update(double t_s, double x_m, bool valid);

  /// Feeds a device reading at the current time `now_s`: the reading's own capture time is
  /// used for the differences, and a reading with the same seq as the previous one counts
  /// as no new reading (so a device that stops delivering ends up stale).
  void update(double now_s, const DeviceReading& reading);

  /// The estimate at `now_s` (x extrapolated with x_dot from the newest reading).
  HandEstimate estimate(double now_s) const;

  /// True when no valid reading arrived for more than timeout_s before the latest update
  /// time, or none arrived at all since reset().
  bool stale() const;

  /// Valid readings used since the last (re)start, saturating at 3.
  int history() const { return n_; }
  const HandEstimatorParams& params() const { return params_; }

 private:
  void add(double t_s, double x_m);

  HandEstimatorParams params_;
  double now_s_ = 0.0;
  bool updated_ = false;
  std::uint64_t last_seq_ = 0;
  // newest reading and the one before it, and the last raw velocity
  int n_ = 0;
  double t0_ = 0.0, x0_ = 0.0;
  double t1_ = 0.0, x1_ = 0.0;
  double prev_dt_ = 0.0;
  double v_raw_ = 0.0;
  double v_ = 0.0;
  double a_ = 0.0;
};

// ---------------------------------------------------------------------------------------
// Pendulum estimator
// ---------------------------------------------------------------------------------------

/// Parameters of PendulumEstimator.
struct PendulumEstimatorParams {
  int window_frames = 8;            ///< Good frames in the line fit, >= 2 (8 = 35 ms at 200 Hz).
  int max_missing_frames = 10;      ///< stale() after more consecutive missing frames, >= 0.
  double max_extrapolation_s = 0.1; ///< estimate() is invalid this long after the last good frame (s), > 0.
};

/// Throws core::InputError naming the bad field ("pendulum_estimator.window_frames ...").
void validate(const PendulumEstimatorParams& p);

/// Lists the fields for core::TomlReader / core::TomlWriter under "pendulum_estimator.".
template <class V>
void visit(V& v, PendulumEstimatorParams& p) {
  v("pendulum_estimator.window_frames", p.window_frames, "frames in the line fit, >= 2");
  v("pendulum_estimator.max_missing_frames", p.max_missing_frames, "frames, >= 0");
  v("pendulum_estimator.max_extrapolation_s", p.max_extrapolation_s, "s, > 0");
}

/// Output of PendulumEstimator.
struct PendulumEstimate {
  double theta_rad = 0.0;        ///< In [-pi, pi], convention above.
  double theta_dot_rad_s = 0.0;
  double x_m = 0.0;              ///< Hand (hinge) position along world x.
  double x_dot_m_s = 0.0;
  double t_s = 0.0;              ///< Time the estimate refers to (the `now_s` passed in).
  bool valid = false;            ///< Window full, not stale, within max_extrapolation_s.
};

/// Estimates the pendulum state from tracker frames.
///
/// Method: a least-squares line fit, per channel (theta and x), over the last window_frames
/// frames in which both markers were seen. Why a line fit rather than an alpha-beta filter:
/// it uses the frames' real capture times, so a dropout simply leaves a point out instead of
/// needing a special prediction step with gains tuned for a fixed rate; its memory is finite,
/// so a burst of bad frames or a restart is forgotten after window_frames frames; and for a
/// locally linear signal in white noise it is the minimum-variance unbiased slope, with no
/// gains to tune. The cost is O(window_frames) per frame.
///
/// Figures for the default window (8 frames at 200 Hz, span T = 35 ms): the slope has noise
/// sigma_theta / (dt sqrt(N (N^2 - 1) / 12)) = 0.15 sigma_theta / dt, i.e. ~0.009 rad/s for
/// sigma_theta = 2.8e-4 rad (1e-4 m marker noise, 0.5 m pole), against ~0.13 rad/s for a
/// plain difference; it is the velocity at the window centre, so it lags T / 2 = 17.5 ms
/// (bias theta_ddot * T / 2). The fitted value at the newest frame has no lag to first order
/// (bias ~ theta_ddot T^2 / 12) and 0.65 of the per-frame noise.
///
/// estimate(now) extrapolates the fit with its slope from the newest good frame to `now`,
/// which compensates the tracker latency. A frame with either marker missing adds nothing:
/// the estimate keeps predicting from the last fit and the consecutive missing frames are
/// counted; after more than max_missing_frames of them the estimator is stale() and the next
/// good frame restarts the fit from an empty window. theta is unwrapped inside the window so
/// that the fit is continuous across +-pi. No allocation after construction.
class PendulumEstimator {
 public:
  /// Validates `params` (throws core::InputError) and allocates the window.
  explicit PendulumEstimator(const PendulumEstimatorParams& params);

  /// Forgets every frame.
  void reset();

  /// Consumes one frame. Frames must come in increasing capture time (as poll() gives them).
  void update(const TrackerFrame& frame);

  /// The estimate at `now_s`.
  PendulumEstimate estimate(double now_s) const;

  /// True when more than max_missing_frames consecutive frames lacked a marker, or no good
  /// frame arrived since reset().
  bool stale() const;

  /// Consecutive frames with a marker missing, up to the latest frame.
  std::uint64_t missing_frames() const { return missing_; }
  /// Frames with a marker missing since reset().
  std::uint64_t total_missing_frames() const { return total_missing_; }
  /// Frames consumed since reset().
  std::uint64_t frames() const { return frames_; }
  /// Frames since reset() whose markers were closer than kMinMarkerDistance_m, or whose
  /// distance differed from the first good frame's by more than kMaxMarkerDistanceChange of it:
  /// no rigid pole looks like that, so they are left out and the caller treats them as a fault.
  std::uint64_t implausible_frames() const { return implausible_; }
  /// The marker distance of the latest implausible frame, in m.
  double implausible_distance_m() const { return implausible_distance_m_; }
  /// The marker distance of the first good frame since reset() (0 before it), in m.
  double reference_distance_m() const { return reference_distance_m_; }
  /// Markers closer than this are not on a pole the estimator can measure, in m.
  static constexpr double kMinMarkerDistance_m = 0.05;
  /// A rigid pole's markers keep their distance within this fraction.
  static constexpr double kMaxMarkerDistanceChange = 0.1;
  const PendulumEstimatorParams& params() const { return params_; }

 private:
  struct Point {
    double t_s, theta, x;
  };
  void fit();

  PendulumEstimatorParams params_;
  RingBuffer<Point> window_;
  bool have_frame_ = false;
  double last_frame_t_ = 0.0;
  std::uint64_t missing_ = 0;
  std::uint64_t total_missing_ = 0;
  std::uint64_t frames_ = 0;
  double reference_distance_m_ = 0.0;
  std::uint64_t implausible_ = 0;
  double implausible_distance_m_ = 0.0;
  // fit at the newest good frame
  double fit_t_ = 0.0, theta0_ = 0.0, theta_dot_ = 0.0, x0_ = 0.0, x_dot_ = 0.0;
};

/// Parameters of HandFitEstimator.
struct HandFitParams {
  double window_s = 0.01;   ///< readings in the line fit (s), > 0; the estimate lags by about half
  double timeout_s = 0.1;   ///< stale after no new reading for longer than this (s), > 0
};

/// Throws core::InputError naming the bad field.
void validate(const HandFitParams& p);

template <class V>
void visit(V& v, HandFitParams& p) {
  v("hand_fit.window_s", p.window_s, "s, line-fit window over device readings");
  v("hand_fit.timeout_s", p.timeout_s, "s");
}

/// The hand position and velocity at the device's own rate: a least-squares line through the
/// readings of the last window_s. Virtual space drives eq. (1) with the velocity change of this
/// fit over each 20 ms period, which lags the true hand by about window_s / 2, where a second
/// difference at the control period lags by a whole period. No allocation after construction.
class HandFitEstimator {
 public:
  /// `max_rate_hz` bounds the readings a window can hold.
  HandFitEstimator(const HandFitParams& params, double max_rate_hz);
  void reset();
  /// Feeds one reading; a repeated sequence number or an invalid reading is ignored.
  void update(const DeviceReading& reading);
  struct Estimate {
    double x_m = 0.0;
    double x_dot_m_s = 0.0;
    bool valid = false;  ///< at least 3 readings in the window and not stale
  };
  /// The line at `now_s`.
  Estimate estimate(double now_s) const;

 private:
  HandFitParams params_;
  RingBuffer<std::array<double, 2>> buf_;  // (t, x)
  std::uint64_t last_seq_ = 0;
};

}  // namespace vrl::devices
