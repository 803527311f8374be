#pragma once
// Minimum-jerk point-to-point moves (Flash and Hogan), as the hand trajectory of the paper.

namespace vrl::robot {

/// Position, velocity and acceleration of the hand at one instant.
struct HandSample {
  double x_m = 0.0;
  double xdot_m_s = 0.0;
  double xddot_m_s2 = 0.0;
};

/// A quintic move from (x0, v0, a0) to rest at xf in duration_s. With v0 = a0 = 0 it is the
/// classic minimum-jerk profile x0 + (xf - x0)(10 tau^3 - 15 tau^4 + 6 tau^5), tau = t / T.
class MinJerkMove {
 public:
  MinJerkMove() = default;
  MinJerkMove(const HandSample& start, double xf_m, double duration_s);

  /// The planned sample at time t_s after the start; clamped to the end points outside [0, T].
  HandSample at(double t_s) const;

  /// Mean acceleration over [t0, t1]: the velocity change divided by the interval.
  double mean_acceleration(double t0_s, double t1_s) const;

  double duration_s() const { return duration_s_; }
  double target_m() const { return xf_m_; }

 private:
  double c_[6]{};  // polynomial coefficients in t (seconds)
  double duration_s_ = 0.0;
  double xf_m_ = 0.0;
};

/// Timing of the planner: one move per decision, set points at the control period.
struct PlannerParams {
  double move_duration_s = 0.1;     ///< duration of one point-to-point move
  double setpoint_period_s = 0.02;  ///< period at which set points are sent to the arm
};

void validate(const PlannerParams& p);

}  // namespace vrl::robot
