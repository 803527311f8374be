#pragma once
// A MuJoCo simulation of a planar industrial arm whose hand moves along world x at a fixed
// height, optionally carrying a pole hinged at the hand (the cart-pole of Tsubone et al. 2007).
// MuJoCo stays behind a pimpl so that users of this header never see its types.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

struct mjModel_;

namespace vrl::physics {

/// Hinge damping (N m s) that reproduces the velocity decay alpha1 per step of eq. (1):
/// a point mass m at distance l loses alpha1 of its angular velocity per step_s when
/// c = m l^2 alpha1 / step_s.
constexpr double hinge_damping_for_alpha(double mass_kg, double length_m, double alpha1,
                                         double step_s) {
  return mass_kg * length_m * length_m * alpha1 / step_s;
}

/// The joint position servo of the arm controller, specified by the response of the hand.
struct ServoParams {
  /// Natural frequency of the closed loop (hand step response), in Hz.
  double bandwidth_hz = 6.0;
  /// Damping ratio of the closed loop; below 1 the step response overshoots.
  double damping_ratio = 0.8;
  /// Pure transport delay between command_hand() and the servo; a whole number of timesteps.
  double command_delay_s = 0.016;
  /// Fractional static gain error about home_x_m: the hand settles at
  /// home + (1 + e) (x_cmd - home). Zero means exact tracking.
  double tracking_gain_error = 0.0;
  /// Scale of the velocity and acceleration feed-forward taken from command_hand();
  /// 1 tracks smooth trajectories without lag, 0 is a pure position servo.
  double feedforward_gain = 1.0;
  /// A set point is extrapolated with its velocity and acceleration for at most this long
  /// after it was issued, then held; it bridges the gap between sparse set points.
  double extrapolate_max_s = 0.02;
};

/// How the hinge's Coulomb friction is simulated.
enum class FrictionModel {
  /// MuJoCo's frictionloss: a constraint solved with the dynamics at every step (exact stick).
  kConstraint,
  /// An explicit torque -F clamp(omega / v, -1, 1) with v = friction_velocity_rad_s: a
  /// regularised Coulomb law that creeps at |omega| < v instead of sticking, and leaves MuJoCo
  /// no constraint to solve (a real control period about a quarter cheaper).
  kTorque,
};
/// "constraint" or "torque", the setting pole.friction_model.
std::string_view to_string(FrictionModel f);
/// Parses pole.friction_model; throws core::InputError for an unknown name.
void from_string(std::string_view text, FrictionModel& out);

/// The pole hinged at the hand about y. Its reaction on the arm comes from the simulation.
struct PoleParams {
  bool enabled = false;
  /// Distance from the hinge to the centre of mass (the point mass), in m.
  double length_m = 0.9;
  double mass_kg = 0.2;
  /// Extra inertia about the centre of mass; 0 makes the pole a point mass.
  double rod_inertia_kgm2 = 0.0;
  /// Viscous hinge damping; the default equals alpha1 = 0.01 per 0.02 s step of eq. (1).
  double hinge_damping_Nms = hinge_damping_for_alpha(0.2, 0.9, 0.01, 0.02);
  /// Coulomb friction torque of the hinge.
  double hinge_friction_Nm = 0.0;
  FrictionModel friction_model = FrictionModel::kConstraint;
  /// The torque model's regularisation: below this hinge speed the friction torque is
  /// proportional to the speed, in rad/s.
  double friction_velocity_rad_s = 1e-3;
};

struct ArmParams {
  /// MJCF file: models/arm.xml without a pole, models/arm_pole.xml with one.
  std::string model_path;
  /// Physics timestep; overrides the one in the file.
  double timestep_s = 0.001;
  /// Hand x after construction, and the origin of the tracking gain error.
  double home_x_m = 0.0;
  /// Working height of the hand above the floor.
  double hand_height_m = 0.7;
  ServoParams servo;
  PoleParams pole;
};

/// Throws vrl::core::InputError naming the first bad field, e.g.
/// "physics: pole.mass_kg must be > 0 (got -1)", or a missing model file.
/// Checks that need the model (workspace limits) happen in the ArmWorld constructor.
void validate(const ArmParams& params);

/// The path of a bundled model: models/ in vrl's data folder (core::data_dir). Throws
/// core::InputError when that folder is not found.
std::string bundled_model_path(bool with_pole);

/// Sites a simulated motion tracker can see.
enum class Marker { kHand, kPoleTip };

/// The arm, its servo and the optional pole. Hand motion is commanded as set points along x;
/// closed-form inverse kinematics keeps the hand level at hand_height_m. All readings are
/// simulator truth. The pole angle follows eq. (1): theta = 0 is upright and theta > 0 leans the
/// top toward -x, so positive hand acceleration increases theta.
///
/// The object is movable but not copyable; a moved-from ArmWorld may only be destroyed or
/// assigned to. Nothing is allocated after construction.
class ArmWorld {
 public:
  /// Loads the model, applies the parameters and resets to (home_x_m, theta = 0).
  /// Throws vrl::core::InputError for bad parameters or a model that cannot be loaded.
  explicit ArmWorld(const ArmParams& params);
  ~ArmWorld();
  ArmWorld(ArmWorld&&) noexcept;
  ArmWorld& operator=(ArmWorld&&) noexcept;
  ArmWorld(const ArmWorld&) = delete;
  ArmWorld& operator=(const ArmWorld&) = delete;

  /// Places the arm by inverse kinematics with the hand at hand_x_m, all velocities zero, the
  /// pole (if any) at pole_theta_rad, time zero and the delay line full of hand_x_m.
  /// Throws InputError when hand_x_m is outside [hand_x_min_m(), hand_x_max_m()].
  void reset(double hand_x_m, double pole_theta_rad = 0.0);

  /// Sets the latest hand set point. It reaches the servo command_delay_s later and is then
  /// extrapolated with its velocity and acceleration (see ServoParams::extrapolate_max_s).
  /// Throws InputError for non-finite values or x outside the workspace.
  void command_hand(double x_m, double xdot_m_s = 0.0, double xddot_m_s2 = 0.0);

  /// Advances by dt_s, which must be a whole number of timesteps (aborts otherwise).
  void step(double dt_s);

  double time_s() const;
  double timestep_s() const;

  double hand_x_m() const;
  double hand_xdot_m_s() const;
  /// Mean hand acceleration over the last physics timestep (zero right after reset).
  double hand_xddot_m_s2() const;
  double hand_z_m() const;

  bool has_pole() const;
  /// Pole angle from upright in the eq. (1) convention; 0 without a pole.
  double pole_theta_rad() const;
  double pole_theta_dot_rad_s() const;

  /// World position of a marker site; kPoleTip sits at the pole's centre of mass
  /// (pole.length_m from the hinge). Aborts for kPoleTip without a pole.
  std::array<double, 3> marker_position(Marker marker) const;

  /// Reachable hand x at the working height (elbow between 20 and 160 degrees).
  double hand_x_min_m() const;
  double hand_x_max_m() const;

  /// Gravity along -z as set in the model, in m/s^2.
  double gravity_m_s2() const;

 private:
  // a copy of the model for benchmarks (arm_world_mujoco.h)
  friend ::mjModel_* copy_mujoco_model(const ArmWorld& world);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vrl::physics
