#include "vrl/devices/estimator.h"

#include <cmath>

#include "vrl/core/portable_math.h"
#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/units.h"

namespace vrl::devices {

// ---------------------------------------------------------------------------------------
// HandEstimator
// ---------------------------------------------------------------------------------------

void validate(const HandEstimatorParams& p) {
  using core::require;
  require(std::isfinite(p.timeout_s) && p.timeout_s > 0, "hand_estimator.timeout_s", "> 0",
          p.timeout_s);
  require(p.timeout_s <= 60.0, "hand_estimator.timeout_s", "in (0, 60]", p.timeout_s);
  require(p.velocity_smoothing >= 0 && p.velocity_smoothing < 1,
          "hand_estimator.velocity_smoothing", "in [0, 1)", p.velocity_smoothing);
  require(p.accel_smoothing >= 0 && p.accel_smoothing < 1, "hand_estimator.accel_smoothing",
          "in [0, 1)", p.accel_smoothing);
}

HandEstimator::HandEstimator(const HandEstimatorParams& params)
    : params_((validate(params), params)) {}

void HandEstimator::reset() {
  updated_ = false;
  now_s_ = 0.0;
  last_seq_ = 0;
  n_ = 0;
}

void HandEstimator::update(double t_s, double x_m, bool valid) {
  now_s_ = t_s;
  updated_ = true;
  if (valid && std::isfinite(x_m) && std::isfinite(t_s)) add(t_s, x_m);
}

void HandEstimator::update(double now_s, const DeviceReading& reading) {
  now_s_ = now_s;
  updated_ = true;
  // the same seq again means the device delivered nothing new since the last call
  if (!reading.valid || reading.seq == last_seq_) return;
  last_seq_ = reading.seq;
  if (std::isfinite(reading.x_m) && std::isfinite(reading.t_s)) add(reading.t_s, reading.x_m);
}

void HandEstimator::add(double t_s, double x_m) {
  if (n_ > 0 && t_s <= t0_) return;
  // after a gap longer than the timeout the old readings say nothing about the velocity
  if (n_ > 0 && t_s - t0_ > params_.timeout_s) n_ = 0;
  if (n_ == 0) {
    t0_ = t_s;
    x0_ = x_m;
    v_ = a_ = v_raw_ = 0.0;
    n_ = 1;
    return;
  }
  t1_ = t0_;
  x1_ = x0_;
  const double dt = t_s - t1_;
  const double v_raw = (x_m - x1_) / dt;
  const double sv = params_.velocity_smoothing;
  const double sa = params_.accel_smoothing;
  if (n_ == 1) {
    v_ = v_raw;
  } else {
    // the two raw velocities sit at the midpoints of their steps
    const double a_raw = (v_raw - v_raw_) / (0.5 * (dt + prev_dt_));
    a_ = n_ == 2 ? a_raw : sa * a_ + (1 - sa) * a_raw;
    v_ = sv * v_ + (1 - sv) * v_raw;
  }
  prev_dt_ = dt;
  v_raw_ = v_raw;
  t0_ = t_s;
  x0_ = x_m;
  if (n_ < 3) ++n_;
}

bool HandEstimator::stale() const {
  if (!updated_ || n_ == 0) return true;
  return now_s_ - t0_ > params_.timeout_s;
}

HandEstimate HandEstimator::estimate(double now_s) const {
  HandEstimate e;
  e.t_s = now_s;
  if (n_ == 0) return e;
  e.x_m = x0_ + v_ * (now_s - t0_);
  e.x_dot_m_s = v_;
  e.x_ddot_m_s2 = a_;
  e.valid = n_ >= 3 && now_s - t0_ <= params_.timeout_s;
  return e;
}

// ---------------------------------------------------------------------------------------
// PendulumEstimator
// ---------------------------------------------------------------------------------------

void validate(const PendulumEstimatorParams& p) {
  using core::require;
  require(p.window_frames >= 2 && p.window_frames <= 10000, "pendulum_estimator.window_frames",
          "in [2, 10000]", p.window_frames);
  require(p.max_missing_frames >= 0, "pendulum_estimator.max_missing_frames", ">= 0",
          p.max_missing_frames);
  require(std::isfinite(p.max_extrapolation_s) && p.max_extrapolation_s > 0,
          "pendulum_estimator.max_extrapolation_s", "> 0", p.max_extrapolation_s);
  require(p.max_missing_frames <= 1000000, "pendulum_estimator.max_missing_frames", "in [0, 1e6]",
          p.max_missing_frames);
  require(p.max_extrapolation_s <= 60.0, "pendulum_estimator.max_extrapolation_s", "in (0, 60]",
          p.max_extrapolation_s);
}

PendulumEstimator::PendulumEstimator(const PendulumEstimatorParams& params)
    : params_((validate(params), params)),
      window_(static_cast<std::size_t>(params.window_frames)) {}

void PendulumEstimator::reset() {
  window_.clear();
  have_frame_ = false;
  missing_ = total_missing_ = frames_ = 0;
  reference_distance_m_ = 0.0;
  implausible_ = 0;
  implausible_distance_m_ = 0.0;
}

void PendulumEstimator::update(const TrackerFrame& frame) {
  VRL_CHECK(!have_frame_ || frame.t_s > last_frame_t_);
  have_frame_ = true;
  last_frame_t_ = frame.t_s;
  ++frames_;

  const Marker& hand = frame.markers[kHandMarker];
  const Marker& tip = frame.markers[kTipMarker];
  const bool good = hand.visible && tip.visible && std::isfinite(hand.x_m) &&
                    std::isfinite(hand.z_m) && std::isfinite(tip.x_m) && std::isfinite(tip.z_m);
  if (!good) {
    ++missing_;
    ++total_missing_;
    return;
  }
  // a rigid pole keeps its markers apart by a fixed distance: markers that sit on each other,
  // or move apart, are a marker somewhere else than on the pole (issue 22 item 9)
  const double dx = tip.x_m - hand.x_m, dz = tip.z_m - hand.z_m;
  const double d = std::sqrt(dx * dx + dz * dz);
  if (d < kMinMarkerDistance_m ||
      (reference_distance_m_ > 0.0 && std::abs(d - reference_distance_m_) > kMaxMarkerDistanceChange * reference_distance_m_)) {
    ++implausible_;
    implausible_distance_m_ = d;
    return;
  }
  if (reference_distance_m_ == 0.0) reference_distance_m_ = d;
  // a stale estimator restarts: the old window is too far in the past to fit through
  if (stale()) window_.clear();
  missing_ = 0;

  const double raw = core::portable_atan2(-(tip.x_m - hand.x_m), tip.z_m - hand.z_m);
  // unwrap against the previous point so that the fit never sees a 2 pi jump
  const double theta =
      window_.empty() ? raw
                      : window_.back().theta + std::remainder(raw - window_.back().theta,
                                                              2 * core::kPi);
  window_.push(Point{frame.t_s, theta, hand.x_m});
  fit();
}

void PendulumEstimator::fit() {
  const std::size_t n = window_.size();
  fit_t_ = window_.back().t_s;
  if (n == 1) {
    theta0_ = window_.back().theta;
    x0_ = window_.back().x;
    theta_dot_ = x_dot_ = 0.0;
    return;
  }
  // times relative to the newest frame keep the sums well conditioned
  double st = 0, sth = 0, sx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    st += window_[i].t_s - fit_t_;
    sth += window_[i].theta;
    sx += window_[i].x;
  }
  const double dn = static_cast<double>(n);
  const double mt = st / dn, mth = sth / dn, mx = sx / dn;
  double stt = 0, stth = 0, stx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dt = window_[i].t_s - fit_t_ - mt;
    stt += dt * dt;
    stth += dt * (window_[i].theta - mth);
    stx += dt * (window_[i].x - mx);
  }
  VRL_CHECK(stt > 0);
  theta_dot_ = stth / stt;
  x_dot_ = stx / stt;
  // the line evaluated at the newest frame (relative time 0)
  theta0_ = mth - theta_dot_ * mt;
  x0_ = mx - x_dot_ * mt;
}

bool PendulumEstimator::stale() const {
  if (window_.empty()) return true;
  return missing_ > static_cast<std::uint64_t>(params_.max_missing_frames);
}

PendulumEstimate PendulumEstimator::estimate(double now_s) const {
  PendulumEstimate e;
  e.t_s = now_s;
  if (window_.empty()) return e;
  const double h = now_s - fit_t_;
  e.theta_rad = std::remainder(theta0_ + theta_dot_ * h, 2 * core::kPi);
  e.theta_dot_rad_s = theta_dot_;
  e.x_m = x0_ + x_dot_ * h;
  e.x_dot_m_s = x_dot_;
  e.valid = window_.full() && !stale() && h <= params_.max_extrapolation_s;
  return e;
}

void validate(const HandFitParams& p) {
  core::require(p.window_s > 0.0, "hand_fit.window_s", "> 0", p.window_s);
  core::require(p.window_s <= 10.0, "hand_fit.window_s", "in (0, 10]", p.window_s);
  core::require(p.timeout_s > 0.0, "hand_fit.timeout_s", "> 0", p.timeout_s);
  core::require(p.timeout_s <= 60.0, "hand_fit.timeout_s", "in (0, 60]", p.timeout_s);
}

HandFitEstimator::HandFitEstimator(const HandFitParams& params, double max_rate_hz)
    : params_((validate(params), params)),
      buf_(static_cast<std::size_t>(std::ceil(params.window_s * max_rate_hz)) + 2) {}

void HandFitEstimator::reset() {
  buf_.clear();
  last_seq_ = 0;
}

void HandFitEstimator::update(const DeviceReading& r) {
  if (!r.valid || r.seq == last_seq_) return;
  last_seq_ = r.seq;
  buf_.push({r.t_s, r.x_m});  // the oldest reading drops out when full
}

HandFitEstimator::Estimate HandFitEstimator::estimate(double now_s) const {
  Estimate e;
  const std::size_t n = buf_.size();
  if (n < 3 || now_s - buf_[n - 1][0] > params_.timeout_s) return e;
  // least squares over the readings inside the window, times relative to the newest
  const double t_end = buf_[n - 1][0];
  double sw = 0, st = 0, sx = 0, stt = 0, stx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = buf_[i][0] - t_end;
    if (t < -params_.window_s - 1e-12) continue;
    sw += 1;
    st += t;
    sx += buf_[i][1];
    stt += t * t;
    stx += t * buf_[i][1];
  }
  const double det = sw * stt - st * st;
  if (sw < 3 || det <= 0) return e;
  const double slope = (sw * stx - st * sx) / det;
  const double icpt = (sx - slope * st) / sw;
  e.x_dot_m_s = slope;
  e.x_m = icpt + slope * (now_s - t_end);
  e.valid = true;
  return e;
}

}  // namespace vrl::devices
