#pragma once
// The arm's servo seen at the hand, without MuJoCo: ArmWorld's set-point handling (delay line,
// extrapolation, static gain error, feed-forward) and its closed-loop law, written on the hand
// coordinate itself. ArmWorld applies the same law in joint space through the arm's inertia at
// home; away from home, and with Coriolis forces and a pole's reaction, the two differ a little
// (test/servo_model_test.cpp measures by how much). Cheap enough to simulate thousands of
// times, which is what fitting a servo to a recorded run needs (experiment/servo_fit.h).

#include <span>
#include <vector>

#include "vrl/physics/arm_world.h"

namespace vrl::physics {

/// One set point as ArmWorld::command_hand() takes it.
struct HandCommand {
  double x_m = 0.0;
  double xdot_m_s = 0.0;
  double xddot_m_s2 = 0.0;
};

/// How the servo model is stepped: the physics step and the set-point period in it.
struct ServoModelTiming {
  double timestep_s = 0.001;  ///< ArmWorld's timestep; the delay is a whole number of them
  int steps_per_period = 20;  ///< physics steps per set point (control_dt / timestep)
  double home_x_m = 0.0;      ///< origin of the tracking gain error
};

/// The hand after every physics step when commands[i] is issued at the start of set-point
/// period i, from the state ArmWorld::reset(x0_m) leaves: hand at rest at x0_m and the delay
/// line full of x0_m. out[n] is ArmWorld::hand_x_m() after n + 1 steps, so out is resized to
/// commands.size() * steps_per_period. Integrates as MuJoCo's Euler integrator does (velocity
/// first, then position with the new velocity). The workspace limits are not modelled: the hand
/// is taken to stay inside them. `servo` must be valid for the timing (physics::validate).
void simulate_servo_hand(const ServoParams& servo, const ServoModelTiming& timing, double x0_m,
                         std::span<const HandCommand> commands, std::vector<double>& out);

}  // namespace vrl::physics
