#pragma once
// The compositions with a real robot in the loop:
//   virtual: the arm moves the haptic device; eq. (1) is driven by the measured hand.
//   real:    the arm carries the pole, seen only through the motion tracker.
// VirtualComposition and RealComposition hold each stage's logic and meet the pieces only through
// robot::Arm, devices::InputDevice, devices::MotionTracker and a Plant, so a lab runs its own
// classes through them. VirtualEnv and RealEnv are those compositions over the MuJoCo stand-ins.

#include <cstdint>
#include <string>

#include "vrl/devices/estimator.h"
#include "vrl/devices/input_device.h"
#include "vrl/devices/tracker.h"
#include "vrl/envs/env.h"
#include "vrl/envs/sim_env.h"
#include "vrl/envs/spaces.h"
#include "vrl/physics/arm_world.h"
#include "vrl/robot/arm.h"
#include "vrl/robot/sim_arm.h"
#include "vrl/safety/supervisor.h"

namespace vrl::envs {

/// How the virtual stage estimates the hand acceleration that drives eq. (1).
enum class HandAccel {
  kFit,         ///< a line fit over the device's readings at its own rate (1 kHz)
  kDifference,  ///< differences of the 20 ms hand estimates
};

/// "fit" or "difference", the setting hardware.hand_accel.
std::string_view to_string(HandAccel a);
/// Parses hardware.hand_accel; throws core::InputError for an unknown name.
void from_string(std::string_view text, HandAccel& out);

/// Stand-ins of the hardware, each with its own parameters.
struct HardwareParams {
  physics::ArmParams arm;                        ///< servo, pole, model file ("" = bundled)
  devices::HapticParams device;
  devices::TrackerParams tracker;
  devices::HandEstimatorParams hand_estimator;
  devices::PendulumEstimatorParams pendulum_estimator;
  devices::HandFitParams hand_fit;
  HandAccel hand_accel = HandAccel::kFit;  ///< virtual only
  double warmup_s = 0.1;  ///< sensors run this long, hand held still, before a trial starts
  safety::SafetyParams safety;  ///< the supervisor's limits ([safety])
};

/// The seed of the sensors' own noise stream, derived from the run seed. Sensor noise has its
/// own stream so that a device in another process reproduces the embedded run exactly.
std::uint64_t sensor_seed(std::uint64_t run_seed);

void validate(const HardwareParams& p, const TimingParams& t);

/// The arm's parameters as an environment builds its world: the physics step of `t`, the pole
/// on or off, the bundled model when none is named. The robot node builds the same world.
physics::ArmParams arm_params(const HardwareParams& hw, const TimingParams& t, bool with_pole);

/// The simulated world under an embedded composition: what a lab's own hardware does by itself.
/// The environment's loop calls it once per physics step; each call moves the simulation on and
/// shows the simulated sensors their truth. The loop reaches the arm and the sensors only through
/// robot::Arm, devices::InputDevice and devices::MotionTracker.
class Plant {
 public:
  virtual ~Plant() = default;
  /// A trial starts with the pole (if any) at `theta0_rad`; called before the arm is activated.
  virtual void begin_trial(double theta0_rad) = 0;
  /// A control period from trial time `t_start_s` to `t_end_s` is about to run its physics steps
  /// (`index`: warm-up periods <= 0, then 1, 2, ...): after its set point went to the arm, or in
  /// the warm-up (`hold`) with none sent. A plant whose world lives elsewhere moves it here
  /// (net::NodePlant); the default does nothing.
  virtual void begin_period(std::int64_t /*index*/, double /*t_start_s*/, double /*t_end_s*/, bool /*hold*/) {}
  /// One physics step ending at trial time `t_s`: the physics advances unless `hold` (the
  /// warm-up holds the world still), then the simulated sensors sample their truth at `t_s`,
  /// with noise from `rng`.
  virtual void physics_step(double t_s, bool hold, core::Rng& rng) = 0;
  /// How late the latest physics step of the current period began, in seconds (0 when on
  /// time): a plant on the wall clock (WallClockPlant) reports it, a simulated one never is.
  virtual double period_lateness_s() const { return 0.0; }
  /// Whether its physics steps keep the wall clock's pace.
  virtual bool paced() const { return false; }
};

/// Common loop of the two compositions: plan, command the arm, advance the plant, measure.
class ArmEnvBase : public Env {
 public:
  Observation reset(core::Rng& rng) override;
  StepResult step(double u_m, core::Rng& rng) override;
  int control_steps_per_decision() const override { return steps_per_decision_; }
  double control_dt_s() const override { return timing_.control_dt_s; }
  std::string_view fault() const override { return fault_; }
  void shutdown() override { supervisor_.deactivate_all(); }
  /// E-stops every piece, the one whose call is running (a hung one) last.
  void estop(std::string_view reason) override { supervisor_.estop_all(reason, supervisor_.monitor().current().piece); }
  std::string_view safety_stop() const override { return supervisor_.stop_reason(); }
  std::int64_t late_periods() const override { return late_periods_total_; }
  bool paced() const override { return plant_.paced(); }
  safety::CallMonitor* call_monitor() override { return &supervisor_.monitor(); }

 protected:
  /// Validates the settings (throws core::InputError). `arm` and `plant` must outlive the
  /// environment.
  ArmEnvBase(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw, std::uint64_t run_seed,
             robot::Arm& arm, Plant& plant);
  /// Starts the sensors for a trial whose initial angle is theta0.
  virtual void begin(double theta0_rad, core::Rng& rng) = 0;
  /// Takes in what the sensors delivered by trial time t_s (after each physics step).
  virtual void deliver(double t_s) = 0;
  /// The state at the end of a control period, or false if the measurement is not usable.
  virtual bool measure(double t_s, Observation& obs, double& x_measured_m) = 0;
  /// Why the sensor cannot measure ("device: ..." when it is in kError or kEstopped), or "" (the
  /// default, for a composition without a sensor of its own).
  virtual std::string sensor_fault() const { return {}; }

  TaskParams task_;
  TimingParams timing_;
  HardwareParams hw_;
  /// Every piece is registered with it; subclasses add their sensor and mark its calls.
  safety::Supervisor supervisor_;
  int sensor_piece_ = -1;  ///< the sensor's index in supervisor_, once added

 private:
  // the arm's own measurement at the end of a period, checked (a safety stop when it fails)
  bool arm_ok(double t_s, double x_command_m, bool warmup);
  // the plant's lateness after a period: a period too late, or too many late in a row, hold the
  // arm and void the trial (true); never a burst of catch-up set points
  bool overran();

  robot::Arm& arm_;
  Plant& plant_;
  int steps_per_decision_;
  int physics_per_control_;
  double t_s_ = 0.0;  // trial time; the warm-up runs at negative times
  std::uint64_t seq_ = 0;
  core::Rng sensor_rng_;
  robot::HandPlanner plan_;
  Observation obs_;
  bool obs_valid_ = false;
  std::string fault_;
  int arm_piece_ = -1;
  int plant_piece_ = -1;
  int late_in_a_row_ = 0;
  std::int64_t late_periods_total_ = 0;
};

/// The virtual stage over any arm and input device: the arm moves the device, and eq. (1) is
/// driven by the device's readings (envs::VirtualSpace). Each trial configures and activates the
/// arm (hand at rest at x = 0) and the device, then runs the sensors for hardware.warmup_s on
/// the held hand before the first decision. `arm`, `device` and `plant` are used only through
/// their interfaces and must outlive the composition. Throws core::InputError for bad settings.
class VirtualComposition : public ArmEnvBase {
 public:
  VirtualComposition(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
                     std::uint64_t run_seed, robot::Arm& arm, devices::InputDevice& device, Plant& plant);
  std::string_view name() const override { return "virtual"; }

 private:
  void begin(double theta0_rad, core::Rng& rng) final;
  void deliver(double t_s) final;
  bool measure(double t_s, Observation& obs, double& x_measured_m) final;
  std::string sensor_fault() const final;

  devices::InputDevice& input_;
  VirtualSpace space_;
};

/// The real stage over any arm and motion tracker: the arm carries the pole, seen only through
/// the tracker's frames (envs::RealSpace, the pendulum estimator). The trial's lifecycle is the
/// virtual stage's, with the tracker in place of the device. `arm`, `tracker` and `plant` are
/// used only through their interfaces and must outlive the composition. Throws
/// core::InputError for bad settings.
class RealComposition : public ArmEnvBase {
 public:
  RealComposition(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
                  std::uint64_t run_seed, robot::Arm& arm, devices::MotionTracker& tracker, Plant& plant);
  std::string_view name() const override { return "real"; }

 private:
  void begin(double theta0_rad, core::Rng& rng) final;
  void deliver(double t_s) final;
  bool measure(double t_s, Observation& obs, double& x_measured_m) final;
  std::string sensor_fault() const final;

  devices::MotionTracker& input_;
  RealSpace space_;
  devices::TrackerFrame frame_;
};

/// The stand-ins of the virtual stage: the MuJoCo arm, the simulated haptic device, and the
/// plant that steps the one and shows the other the hand. Construction validates the settings
/// and checks that the arm's reach covers the failure region (throws core::InputError).
struct VirtualStandIns {
  VirtualStandIns(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw);
  robot::SimArm arm;
  devices::SimHapticDevice device;
  class DevicePlant final : public Plant {
   public:
    DevicePlant(robot::SimArm& arm, devices::SimHapticDevice& device) : arm_(arm), device_(device) {}
    void begin_trial(double theta0_rad) override { arm_.set_pole_angle(theta0_rad); }
    void physics_step(double t_s, bool hold, core::Rng& rng) override;

   private:
    robot::SimArm& arm_;
    devices::SimHapticDevice& device_;
  } plant{arm, device};
};

/// The stand-ins of the real stage: the MuJoCo arm carrying the MuJoCo pole, the simulated
/// tracker, and the plant that steps the one and shows the other the markers. Construction
/// checks what VirtualStandIns' does.
struct RealStandIns {
  RealStandIns(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw);
  robot::SimArm arm;
  devices::SimTracker tracker;
  class PolePlant final : public Plant {
   public:
    PolePlant(robot::SimArm& arm, devices::SimTracker& tracker) : arm_(arm), tracker_(tracker) {}
    void begin_trial(double theta0_rad) override { arm_.set_pole_angle(theta0_rad); }
    void physics_step(double t_s, bool hold, core::Rng& rng) override;

   private:
    robot::SimArm& arm_;
    devices::SimTracker& tracker_;
  } plant{arm, tracker};
};

/// The virtual stage embedded: VirtualComposition over the stand-ins.
class VirtualEnv final : private VirtualStandIns, public VirtualComposition {
 public:
  VirtualEnv(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
             std::uint64_t run_seed = 1);
  /// The stand-ins are vrl's own code, which does not hang.
  bool needs_watchdog() const override { return false; }
};

/// The real stage embedded: RealComposition over the stand-ins.
class RealEnv final : private RealStandIns, public RealComposition {
 public:
  RealEnv(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
          std::uint64_t run_seed = 1);
  /// The stand-ins are vrl's own code, which does not hang.
  bool needs_watchdog() const override { return false; }
  /// Simulator truth, for tests and the estimator's error only; the learner never sees it.
  double true_theta_rad() const { return arm.world().pole_theta_rad(); }
};

}  // namespace vrl::envs
