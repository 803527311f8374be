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

/// The hand's plan as every environment runs it: one minimum-jerk move per decision, starting
/// from wherever the plan is when the decision comes (its position, velocity and acceleration),
/// so that moves blend without a jump.
class HandPlanner {
 public:
  explicit HandPlanner(double move_duration_s) : duration_s_(move_duration_s) { reset(); }
  /// At rest at x = 0, as a trial starts.
  void reset() {
    move_ = MinJerkMove({0.0, 0.0, 0.0}, 0.0, duration_s_);
    t_s_ = 0.0;
  }
  /// A new move by u_m from the plan now.
  void decide(double u_m) {
    const HandSample start = move_.at(t_s_);
    move_ = MinJerkMove(start, start.x_m + u_m, duration_s_);
    t_s_ = 0.0;
  }
  /// The plan `ahead_s` after now.
  HandSample at(double ahead_s = 0.0) const { return move_.at(t_s_ + ahead_s); }
  /// The plan's mean acceleration between `from_s` and `to_s` after now.
  double mean_acceleration(double from_s, double to_s) const {
    return move_.mean_acceleration(t_s_ + from_s, t_s_ + to_s);
  }
  void advance(double dt_s) { t_s_ += dt_s; }

 private:
  double duration_s_;
  MinJerkMove move_;
  double t_s_ = 0.0;  // time since the current move began
};

/// Timing of the planner: one move per decision, set points at the control period.
struct PlannerParams {
  double move_duration_s = 0.1;     ///< duration of one point-to-point move
  double setpoint_period_s = 0.02;  ///< period at which set points are sent to the arm
};

void validate(const PlannerParams& p);

}  // namespace vrl::robot
