#include "vrl/envs/arm_envs.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/units.h"
#include "vrl/envs/control_loop.h"

namespace vrl::envs {

physics::ArmParams arm_params(const HardwareParams& hw, const TimingParams& t, bool with_pole) {
  physics::ArmParams a = hw.arm;
  a.timestep_s = t.physics_dt_s;
  a.pole.enabled = with_pole;
  if (a.model_path.empty()) a.model_path = physics::bundled_model_path(with_pole);
  return a;
}

namespace {
constexpr std::array<std::string_view, 2> kHandAccelNames = {"fit", "difference"};
}  // namespace

std::string_view to_string(HandAccel a) { return kHandAccelNames[static_cast<std::size_t>(a)]; }

void from_string(std::string_view text, HandAccel& out) {
  core::parse_choice("hardware.hand_accel", text, kHandAccelNames, out);
}

void validate(const HardwareParams& p, const TimingParams& t) {
  validate(t);
  physics::validate(arm_params(p, t, p.arm.pole.enabled));
  devices::validate(p.device);
  devices::validate(p.tracker);
  devices::validate(p.hand_estimator);
  devices::validate(p.pendulum_estimator);
  devices::validate(p.hand_fit);
  safety::validate(p.safety);
  core::require(p.warmup_s >= 0.0 && p.warmup_s <= 10.0, "hardware.warmup_s", "in [0, 10]", p.warmup_s);
}

std::uint64_t sensor_seed(std::uint64_t run_seed) { return run_seed * 0x9e3779b97f4a7c15ULL + 0x5eed; }

namespace {

// What every composition needs, whatever its pieces (the stand-ins also check the arm's model): a
// lab's composition must throw for bad timing before steps_per aborts. The estimators check
// their own parameters when built.
const TaskParams& validated(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw) {
  validate(task, timing);
  devices::validate(hw.device);  // its rate sizes the hand fit
  safety::validate(hw.safety);
  if (hw.safety.workspace_x_m < task.failure.x_max_m) {
    throw core::InputError(fmt::format("safety.workspace_x_m ({} m) is smaller than failure.x_max_m ({} m): the "
                                       "supervisor would stop the arm inside the task's own region",
                                       hw.safety.workspace_x_m, task.failure.x_max_m));
  }
  core::require(hw.warmup_s >= 0.0 && hw.warmup_s <= 10.0, "hardware.warmup_s", "in [0, 10]", hw.warmup_s);
  return task;
}

}  // namespace

ArmEnvBase::ArmEnvBase(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
                       std::uint64_t run_seed, robot::Arm& arm, Plant& plant)
    : task_(validated(task, timing, hw)),
      timing_(timing),
      hw_(hw),
      supervisor_(hw.safety),
      arm_(arm),
      plant_(plant),
      steps_per_decision_(core::steps_per(timing.control_dt_s, timing.decision_dt_s)),
      physics_per_control_(core::steps_per(timing.physics_dt_s, timing.control_dt_s)),
      sensor_rng_(sensor_seed(run_seed)),
      plan_(task.planner.move_duration_s) {
  arm_piece_ = supervisor_.add("arm", arm);
  plant_piece_ = supervisor_.add("plant");
}

bool ArmEnvBase::arm_ok(double t_s, double x_command_m, bool warmup) {
  robot::HandMeasurement m;
  {
    safety::CallScope call(supervisor_.monitor(), arm_piece_, "measure");
    m = arm_.measure();
  }
  return supervisor_.check_arm(m, t_s, x_command_m, warmup);
}

bool ArmEnvBase::overran() {
  const double late = plant_.period_lateness_s();
  if (late <= timing_.physics_dt_s) {
    late_in_a_row_ = 0;
    return false;
  }
  ++late_periods_total_;
  ++late_in_a_row_;
  const auto& p = supervisor_.params();
  if (late > p.max_overrun_s) {
    fault_ = fmt::format("overrun: control period {} began {:.3f} s late (safety.max_overrun_s = {} s); the arm "
                         "holds and the trial is void", seq_, late, p.max_overrun_s);
  } else if (late_in_a_row_ >= p.max_late_periods) {
    fault_ = fmt::format("overrun: {} control periods in a row began late (safety.max_late_periods = {}); the arm "
                         "holds and the trial is void", late_in_a_row_, p.max_late_periods);
  } else {
    return false;
  }
  safety::CallScope call(supervisor_.monitor(), arm_piece_, "deactivate");
  arm_.deactivate();
  return true;
}

Observation ArmEnvBase::reset(core::Rng& rng) {
  if (const auto why = supervisor_.stop_reason(); !why.empty()) {
    throw core::InputError(std::string(name()) + " environment: a safety stop latched (" + std::string(why) +
                           "); recovery is a new run");
  }
  supervisor_.begin_trial();
  auto& mon = supervisor_.monitor();
  const double theta0 = core::deg_to_rad(task_.theta0_std_deg) * rng.normal();
  {
    safety::CallScope call(mon, plant_piece_, "begin_trial");
    plant_.begin_trial(theta0);
  }
  {
    safety::CallScope call(mon, arm_piece_, "deactivate");
    arm_.deactivate();
  }
  {
    safety::CallScope call(mon, arm_piece_, "configure");
    arm_.configure();
  }
  {
    safety::CallScope call(mon, arm_piece_, "activate");
    arm_.activate(0.0);
  }
  if (arm_.state() != core::Lifecycle::kActive) {
    throw core::InputError(std::string(name()) + " environment: the arm did not activate at home: " +
                           std::string(arm_.error()));
  }
  plan_.reset();
  seq_ = 0;
  late_in_a_row_ = 0;
  fault_.clear();
  begin(theta0, rng);
  if (const auto why = sensor_fault(); !why.empty()) {
    throw core::InputError(std::string(name()) + " environment: the sensor did not start: " + why);
  }
  // the sensors run on the held pose before release, so the first estimate is valid
  const double dt = timing_.control_dt_s;
  const double h = timing_.physics_dt_s;
  const bool held = run_warmup(hw_.warmup_s, dt, [&](std::int64_t index, double t0, double t1) {
    {
      safety::CallScope call(mon, plant_piece_, "begin_period");
      plant_.begin_period(index, t0, t1, true);
    }
    if (arm_.state() != core::Lifecycle::kActive) return false;
    for (int k = 1; k <= physics_per_control_; ++k) {
      {
        safety::CallScope call(mon, plant_piece_, "physics_step");
        plant_.physics_step(t0 + k * h, true, sensor_rng_);
      }
      deliver(t0 + k * h);
    }
    if (!sensor_fault().empty()) return false;
    // the held arm's own measurement: valid, finite and inside the workspace
    if (!arm_ok(t1, 0.0, true)) return false;
    double x_meas = 0.0;
    obs_valid_ = measure(t1, obs_, x_meas);
    return true;
  });
  t_s_ = 0.0;
  if (!held) {
    obs_valid_ = false;
    if (arm_.state() != core::Lifecycle::kActive) {
      throw core::InputError(std::string(name()) + " environment: the arm faulted during the warm-up: " +
                             std::string(arm_.error()));
    }
    throw core::InputError(std::string(name()) + " environment: the sensor faulted during the warm-up: " +
                           sensor_fault());
  }
  if (!obs_valid_) {
    throw core::InputError(std::string(name()) + " environment: no valid measurement after the " +
                           std::to_string(hw_.warmup_s) +
                           " s warm-up; raise hardware.warmup_s or the sensor rate");
  }
  return obs_;
}

StepResult ArmEnvBase::step(double u_m, core::Rng& /*rng*/) {
  if (const char* why = refuse_decision(obs_valid_, u_m)) {
    fault_ = why;
    StepResult r;
    r.status = StepStatus::kFault;
    r.obs = obs_;
    return r;
  }
  plan_.decide(u_m);
  auto& mon = supervisor_.monitor();
  const double dt = timing_.control_dt_s;
  const double h = timing_.physics_dt_s;
  const auto period = [&] {
    PeriodResult out;
    const auto target = period_target(plan_, dt);
    {
      safety::CallScope call(mon, arm_piece_, "command");
      arm_.command({t_s_, ++seq_, target});
    }
    if (arm_.state() != core::Lifecycle::kActive) {
      fault_ = "arm: " + std::string(arm_.error());
      return out;
    }
    {
      safety::CallScope call(mon, plant_piece_, "begin_period");
      plant_.begin_period(static_cast<std::int64_t>(seq_), t_s_, t_s_ + dt, false);
    }
    for (int k = 0; k < physics_per_control_; ++k) {
      {
        safety::CallScope call(mon, plant_piece_, "physics_step");
        plant_.physics_step(t_s_ + (k + 1) * h, false, sensor_rng_);
      }
      deliver(t_s_ + (k + 1) * h);
    }
    plan_.advance(dt);
    t_s_ += dt;
    // a faulted sensor ends the decision at once, naming itself: no set point follows from an
    // estimate that outlives its data
    if (auto why = sensor_fault(); !why.empty()) {
      fault_ = std::move(why);
      obs_valid_ = false;
      return out;
    }
    // a late period holds the arm: no burst of catch-up set points
    if (overran()) {
      obs_valid_ = false;
      return out;
    }
    // the arm's own measurement against its set point: a safety stop when it fails
    if (!arm_ok(t_s_, target.x_m, false)) {
      fault_ = std::string(supervisor_.stop_reason());
      obs_valid_ = false;
      return out;
    }
    double x_meas = 0.0;
    obs_valid_ = measure(t_s_, obs_, x_meas);
    return PeriodResult{true, obs_valid_, obs_, t_s_, target.x_m, x_meas};
  };
  StepResult r = run_decision(steps_per_decision_, period, observer_, task_.failure, fault_);
  r.obs = obs_;
  return r;
}

namespace {

// the arm the stage's world is built with, after every setting is checked; its reach must cover
// the failure region
robot::SimArm checked_arm(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
                          bool with_pole) {
  validate(task, timing);
  validate(hw, timing);
  robot::SimArm arm(arm_params(hw, timing, with_pole));
  const double reach = std::min(-arm.world().hand_x_min_m(), arm.world().hand_x_max_m());
  if (task.failure.x_max_m > reach) {
    throw core::InputError("config: failure.x_max_m (" + std::to_string(task.failure.x_max_m) +
                           " m) exceeds the arm's reach about x = 0 (" + std::to_string(reach) + " m)");
  }
  return arm;
}

}  // namespace

VirtualStandIns::VirtualStandIns(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw)
    : arm(checked_arm(task, timing, hw, false)), device(hw.device) {}

void VirtualStandIns::DevicePlant::physics_step(double t_s, bool hold, core::Rng& rng) {
  if (!hold) arm_.step_physics();
  device_.sample(t_s, arm_.world().hand_x_m(), 0.0, arm_.world().hand_z_m(), rng);
}

RealStandIns::RealStandIns(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw)
    : arm(checked_arm(task, timing, hw, true)), tracker(hw.tracker) {}

void RealStandIns::PolePlant::physics_step(double t_s, bool hold, core::Rng& rng) {
  if (!hold) arm_.step_physics();
  const auto hand = arm_.world().marker_position(physics::Marker::kHand);
  const auto tip = arm_.world().marker_position(physics::Marker::kPoleTip);
  tracker_.sample(t_s, {hand, tip}, rng);
}

VirtualComposition::VirtualComposition(const TaskParams& task, const TimingParams& timing,
                                       const HardwareParams& hw, std::uint64_t run_seed, robot::Arm& arm,
                                       devices::InputDevice& device, Plant& plant)
    : ArmEnvBase(task, timing, hw, run_seed, arm, plant), input_(device), space_(task, timing, hw) {
  sensor_piece_ = supervisor_.add("device", device);
}

namespace {
// a sensor's trial start: a trial restarts its schedule
template <class Sensor>
void restart(Sensor& s, safety::CallMonitor& mon, int piece) {
  {
    safety::CallScope call(mon, piece, "deactivate");
    s.deactivate();
  }
  {
    safety::CallScope call(mon, piece, "configure");
    s.configure();
  }
  safety::CallScope call(mon, piece, "activate");
  s.activate();
}
}  // namespace

void VirtualComposition::begin(double theta0_rad, core::Rng&) {
  restart(input_, supervisor_.monitor(), sensor_piece_);
  space_.begin(theta0_rad);
}

void VirtualComposition::deliver(double t_s) {
  safety::CallScope call(supervisor_.monitor(), sensor_piece_, "latest");
  space_.on_reading(input_.latest(t_s));
}

bool VirtualComposition::measure(double t_s, Observation& obs, double& x_measured_m) {
  devices::DeviceReading reading;
  {
    safety::CallScope call(supervisor_.monitor(), sensor_piece_, "latest");
    reading = input_.latest(t_s);
  }
  return space_.measure(t_s, reading, obs, x_measured_m);
}

namespace {
std::string fault_of(std::string_view what, core::Lifecycle state, std::string_view error) {
  if (state != core::Lifecycle::kError && state != core::Lifecycle::kEstopped) return {};
  return std::string(what) + ": " + std::string(error);
}
}  // namespace

std::string VirtualComposition::sensor_fault() const { return fault_of("device", input_.state(), input_.error()); }

RealComposition::RealComposition(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
                                 std::uint64_t run_seed, robot::Arm& arm, devices::MotionTracker& tracker,
                                 Plant& plant)
    : ArmEnvBase(task, timing, hw, run_seed, arm, plant), input_(tracker), space_(hw.pendulum_estimator) {
  sensor_piece_ = supervisor_.add("tracker", tracker);
}

void RealComposition::begin(double, core::Rng&) {
  restart(input_, supervisor_.monitor(), sensor_piece_);
  space_.begin();
}

void RealComposition::deliver(double t_s) {
  auto& mon = supervisor_.monitor();
  while (true) {
    {
      safety::CallScope call(mon, sensor_piece_, "poll");
      if (!input_.poll(t_s, frame_)) return;
    }
    space_.on_frame(frame_);
  }
}

bool RealComposition::measure(double t_s, Observation& obs, double& x_measured_m) {
  return space_.measure(t_s, obs, x_measured_m);
}

std::string RealComposition::sensor_fault() const {
  auto why = fault_of("tracker", input_.state(), input_.error());
  const auto& e = space_.estimator();
  if (why.empty() && e.implausible_frames() > 0) {
    why = fmt::format("tracker: the hand and pole-tip markers were {:.4f} m apart in {} frame(s) this trial, which no "
                      "rigid pole shows (they stay at least {} m apart, within {:.0f} % of their first distance, {:.4f} m); "
                      "is a marker off the pole?",
                      e.implausible_distance_m(), e.implausible_frames(), devices::PendulumEstimator::kMinMarkerDistance_m,
                      100 * devices::PendulumEstimator::kMaxMarkerDistanceChange, e.reference_distance_m());
  }
  return why;
}

VirtualEnv::VirtualEnv(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw,
                       std::uint64_t run_seed)
    : VirtualStandIns(task, timing, hw), VirtualComposition(task, timing, hw, run_seed, arm, device, plant) {}

RealEnv::RealEnv(const TaskParams& task, const TimingParams& timing, const HardwareParams& hw, std::uint64_t run_seed)
    : RealStandIns(task, timing, hw), RealComposition(task, timing, hw, run_seed, arm, tracker, plant) {}

}  // namespace vrl::envs
