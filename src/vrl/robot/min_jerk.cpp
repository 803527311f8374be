#include "vrl/robot/min_jerk.h"

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/units.h"

namespace vrl::robot {

MinJerkMove::MinJerkMove(const HandSample& start, double xf_m, double duration_s)
    : duration_s_(duration_s), xf_m_(xf_m) {
  VRL_CHECK(duration_s > 0.0);
  const double T = duration_s, T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const double x0 = start.x_m, v0 = start.xdot_m_s, a0 = start.xddot_m_s2;
  const double d = xf_m - x0;
  // boundary conditions x, v, a at 0 and (xf, 0, 0) at T
  c_[0] = x0;
  c_[1] = v0;
  c_[2] = 0.5 * a0;
  c_[3] = (20.0 * d - 12.0 * v0 * T - 3.0 * a0 * T2) / (2.0 * T3);
  c_[4] = (-30.0 * d + 16.0 * v0 * T + 3.0 * a0 * T2) / (2.0 * T4);
  c_[5] = (12.0 * d - 6.0 * v0 * T - a0 * T2) / (2.0 * T5);
}

HandSample MinJerkMove::at(double t_s) const {
  if (t_s <= 0.0) return {c_[0], c_[1], 2.0 * c_[2]};
  if (t_s >= duration_s_) return {xf_m_, 0.0, 0.0};
  const double t = t_s;
  HandSample s;
  s.x_m = c_[0] + t * (c_[1] + t * (c_[2] + t * (c_[3] + t * (c_[4] + t * c_[5]))));
  s.xdot_m_s = c_[1] + t * (2.0 * c_[2] + t * (3.0 * c_[3] + t * (4.0 * c_[4] + t * 5.0 * c_[5])));
  s.xddot_m_s2 = 2.0 * c_[2] + t * (6.0 * c_[3] + t * (12.0 * c_[4] + t * 20.0 * c_[5]));
  return s;
}

double MinJerkMove::mean_acceleration(double t0_s, double t1_s) const {
  VRL_CHECK(t1_s > t0_s);
  return (at(t1_s).xdot_m_s - at(t0_s).xdot_m_s) / (t1_s - t0_s);
}

void validate(const PlannerParams& p) {
  core::require(p.move_duration_s > 0.0, "planner.move_duration_s", "> 0", p.move_duration_s);
  core::require(p.move_duration_s <= 10.0, "planner.move_duration_s", "in (0, 10]", p.move_duration_s);
  core::require(p.setpoint_period_s > 0.0, "planner.setpoint_period_s", "> 0",
                p.setpoint_period_s);
  core::require(p.setpoint_period_s <= 1.0, "planner.setpoint_period_s", "in (0, 1]",
                p.setpoint_period_s);
  if (!core::divides_exactly(p.setpoint_period_s, p.move_duration_s)) {
    throw core::InputError("config: planner.move_duration_s (" +
                           std::to_string(p.move_duration_s) +
                           " s) must be a whole number of planner.setpoint_period_s (" +
                           std::to_string(p.setpoint_period_s) + " s)");
  }
}

}  // namespace vrl::robot
