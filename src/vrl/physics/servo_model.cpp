#include "vrl/physics/servo_model.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "vrl/core/check.h"
#include "vrl/core/units.h"

namespace vrl::physics {

// Mirrors ArmWorld::Impl::apply_control step for step; a change there belongs here too
// (test/servo_model_test.cpp compares the two).
void simulate_servo_hand(const ServoParams& servo, const ServoModelTiming& timing, double x0_m,
                         std::span<const HandCommand> commands, std::vector<double>& out) {
  VRL_CHECK(timing.timestep_s > 0.0 && timing.steps_per_period >= 1);
  const double h = timing.timestep_s;
  const int period = timing.steps_per_period;
  const std::int64_t delay =
      servo.command_delay_s > 0.0 ? core::steps_per(h, servo.command_delay_s) : 0;
  const std::int64_t extrapolate =
      static_cast<std::int64_t>(std::floor(servo.extrapolate_max_s / h + 1e-9));
  const double wn = 2.0 * core::kPi * servo.bandwidth_hz;
  const double kp = wn * wn;
  const double kd = 2.0 * servo.damping_ratio * wn;
  const double ff = servo.feedforward_gain;
  const double gain = 1.0 + servo.tracking_gain_error;
  const double home = timing.home_x_m;

  out.resize(commands.size() * static_cast<std::size_t>(period));
  double x = x0_m, v = 0.0;
  // the servo sees at step n the set point that was latest at step n - delay: before the first
  // one arrives, the x0 the delay line was filled with (issued at step 0, so never extrapolated)
  std::int64_t seen = -delay;  // n - delay
  std::size_t k = 0;           // index of the command seen, once seen >= 0
  std::int64_t age = 0;        // steps since it was issued
  const std::int64_t total = static_cast<std::int64_t>(commands.size()) * period;
  for (std::int64_t n = 0; n < total; ++n, ++seen) {
    double xr = x0_m, xdr = 0.0, xddr = 0.0;
    if (seen >= 0) {
      if (age == period) {
        age = 0;
        ++k;
      }
      const HandCommand& c = commands[k];
      const double tau = static_cast<double>(std::min(age, extrapolate)) * h;
      xr = c.x_m + c.xdot_m_s * tau + 0.5 * c.xddot_m_s2 * tau * tau;
      xdr = c.xdot_m_s + c.xddot_m_s2 * tau;
      xddr = c.xddot_m_s2;
      if (age > extrapolate) xdr = xddr = 0.0;
      ++age;
    }
    xr = home + gain * (xr - home);
    xdr *= gain;
    xddr *= gain;
    const double a = kp * (xr - x) + kd * (ff * xdr - v) + ff * xddr;
    v += h * a;
    x += h * v;
    out[static_cast<std::size_t>(n)] = x;
  }
}

}  // namespace vrl::physics
