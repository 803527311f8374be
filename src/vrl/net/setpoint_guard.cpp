#include "vrl/net/setpoint_guard.h"

#include <fmt/format.h>

#include <cmath>

#include "vrl/core/check.h"

namespace vrl::net {


SetPointGuard::SetPointGuard(const experiment::NetParams& net, double control_dt_s)
    : net_(net), dt_(control_dt_s) {}

void SetPointGuard::reset(double /*home_x_m*/) {
  started_ = false;
  last_period_ = 0;
  last_xdot_ = 0.0;
  must_stop_ = false;
}

std::string SetPointGuard::check(const pb::SetPoint& sp, bool lockstep, double delay_s) {
  must_stop_ = false;
  // sequence: duplicates and old commands are dropped; a gap in lockstep breaks the trial
  if (started_ && sp.period() == last_period_) {
    return fmt::format("duplicated set point for period {} rejected", sp.period());
  }
  if (started_ && sp.period() < last_period_) {
    return fmt::format("out-of-order set point for period {} rejected (period {} already executed)",
                       sp.period(), last_period_);
  }
  must_stop_ = true;
  if (lockstep && started_ && sp.period() != last_period_ + 1) {
    return fmt::format("set point for period {} skips period {}", sp.period(), last_period_ + 1);
  }
  // age: never move on stale data or a command that waited in a queue
  min_delay_ = std::min(min_delay_, delay_s);
  if (!lockstep && delay_s - min_delay_ > net_.watchdog_s) {
    return fmt::format("stale set point for period {}: it arrived {:.3f} s late (watchdog {} s)", sp.period(),
                       delay_s - min_delay_, net_.watchdog_s);
  }
  if (sp.data_age_s() > net_.max_data_age_s) {
    return fmt::format("set point for period {} computed from stale data ({:.3f} s old, limit {} s)", sp.period(),
                       sp.data_age_s(), net_.max_data_age_s);
  }
  if (sp.x_m() < net_.x_min_m || sp.x_m() > net_.x_max_m) {
    return fmt::format("set point x = {:.4f} m outside the workspace [{}, {}] m", sp.x_m(), net_.x_min_m,
                       net_.x_max_m);
  }
  if (std::abs(sp.xdot_m_s()) > net_.v_max_m_s) {
    return fmt::format("set point velocity {:.3f} m/s exceeds the limit {} m/s", sp.xdot_m_s(), net_.v_max_m_s);
  }
  const double accel = (sp.xdot_m_s() - last_xdot_) / dt_;
  if (std::abs(accel) > net_.a_max_m_s2) {
    return fmt::format("set point acceleration {:.2f} m/s^2 exceeds the limit {} m/s^2", accel, net_.a_max_m_s2);
  }
  if (sp.hold() && sp.xdot_m_s() != 0.0) return "a hold set point must have zero velocity";
  must_stop_ = false;
  return {};
}

void SetPointGuard::accept(const pb::SetPoint& sp) {
  started_ = true;
  last_period_ = sp.period();
  last_xdot_ = sp.xdot_m_s();
}

}  // namespace vrl::net
