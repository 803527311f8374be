// A lab's own arm class run through the public compositions, as docs/hardware.md section 3 shows
// it: the composition meets its pieces only through the interfaces, so an arm that forwards every
// call to the stand-in gives bit for bit the embedded environment's run.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "vrl/envs/arm_envs.h"
#include "vrl/test_util/forwarding_arm.h"

namespace vrl::envs {
namespace {

using ::testing::HasSubstr;

// A lab's arm class: it implements robot::Arm by forwarding every call to the MuJoCo stand-in it
// is given, counts the set points and checks that none arrives while the arm is not active. With a
// soft limit it refuses a set point beyond it, as a lab's drive would, and faults the arm.
class LabArm final : public test_util::ForwardingArm {
 public:
  explicit LabArm(robot::SimArm& inner) : ForwardingArm(inner), sim_(inner) {}
  void command(const robot::SetPoint& sp) override {
    ++commands;
    if (state() != core::Lifecycle::kActive) ++commands_while_not_active;
    if (std::abs(sp.target.x_m) > soft_limit_m) return sim_.fault("set point beyond the lab's soft limit");
    ForwardingArm::command(sp);
  }

  int commands = 0;
  int commands_while_not_active = 0;
  double soft_limit_m = INFINITY;

 private:
  robot::SimArm& sim_;
};

struct Recorder final : ControlObserver {
  std::vector<ControlSample> samples;
  void on_control_step(const ControlSample& s) override { samples.push_back(s); }
};

bool same_bits(const Observation& a, const Observation& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_bits(const std::vector<ControlSample>& a, const std::vector<ControlSample>& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), a.size() * sizeof(ControlSample)) == 0;
}

// Runs `decisions` decisions of a seeded random policy on both environments, a new trial after
// each failure or fault, and expects every result bit for bit the same. Returns the control
// periods run.
int expect_same_runs(Env& mine, Env& embedded, int decisions) {
  Recorder seen_mine, seen_embedded;
  mine.set_observer(&seen_mine);
  embedded.set_observer(&seen_embedded);
  core::Rng rng_mine(3), rng_embedded(3), policy(11);
  int periods = 0, trials = 1;
  EXPECT_TRUE(same_bits(mine.reset(rng_mine), embedded.reset(rng_embedded)));
  for (int i = 0; i < decisions; ++i) {
    const double u_m = 0.03 * (policy.uniform() - 0.5);
    const StepResult a = mine.step(u_m, rng_mine);
    const StepResult b = embedded.step(u_m, rng_embedded);
    EXPECT_EQ(a.status, b.status) << "decision " << i;
    EXPECT_EQ(a.control_steps, b.control_steps) << "decision " << i;
    EXPECT_TRUE(same_bits(a.obs, b.obs)) << "decision " << i;
    EXPECT_EQ(mine.fault(), embedded.fault()) << "decision " << i;
    periods += a.control_steps;
    if (a.status != StepStatus::kRunning) {
      EXPECT_TRUE(same_bits(mine.reset(rng_mine), embedded.reset(rng_embedded)))
          << "decision " << i;
      ++trials;
    }
  }
  EXPECT_GT(trials, 1);  // the policy fails trials, so resets are compared too
  EXPECT_TRUE(same_bits(seen_mine.samples, seen_embedded.samples));
  EXPECT_EQ(static_cast<int>(seen_mine.samples.size()), periods);
  return periods;
}

TEST(VirtualComposition, LabArmGivesTheEmbeddedRunBitForBit) {
  const TaskParams task;
  const TimingParams timing;
  const HardwareParams hw;
  VirtualStandIns sim(task, timing, hw);
  LabArm arm(sim.arm);
  VirtualComposition mine(task, timing, hw, 7, arm, sim.device, sim.plant);
  VirtualEnv embedded(task, timing, hw, 7);
  EXPECT_EQ(mine.name(), embedded.name());
  EXPECT_EQ(mine.control_steps_per_decision(), embedded.control_steps_per_decision());
  const int periods = expect_same_runs(mine, embedded, 300);
  EXPECT_EQ(arm.commands, periods);  // every set point went through the lab's class
  EXPECT_EQ(arm.commands_while_not_active, 0);
}

TEST(RealComposition, LabArmAndTheTrackerGiveTheEmbeddedRunBitForBit) {
  const TaskParams task;
  const TimingParams timing;
  const HardwareParams hw;
  RealStandIns sim(task, timing, hw);
  LabArm arm(sim.arm);
  RealComposition mine(task, timing, hw, 7, arm, sim.tracker, sim.plant);
  RealEnv embedded(task, timing, hw, 7);
  EXPECT_EQ(mine.name(), embedded.name());
  const int periods = expect_same_runs(mine, embedded, 300);
  EXPECT_EQ(arm.commands, periods);
  EXPECT_EQ(arm.commands_while_not_active, 0);
}

TEST(VirtualComposition, ArmThatRefusesASetPointVoidsTheTrialWithItsReason) {
  TaskParams task;
  task.theta0_std_deg = 0.0;
  const TimingParams timing;
  const HardwareParams hw;
  VirtualStandIns sim(task, timing, hw);
  LabArm arm(sim.arm);
  arm.soft_limit_m = 0.005;
  VirtualComposition env(task, timing, hw, 1, arm, sim.device, sim.plant);
  core::Rng rng(1);
  env.reset(rng);
  // a 1 cm minimum-jerk move's fourth set point (6.8 mm, at 60 ms) is past the 5 mm limit
  const StepResult r = env.step(0.01, rng);
  EXPECT_EQ(r.status, StepStatus::kFault);
  EXPECT_EQ(r.control_steps, 3);
  EXPECT_EQ(arm.commands, r.control_steps + 1);  // nothing more after the refused one
  EXPECT_EQ(env.fault(), "arm: set point beyond the lab's soft limit");
  EXPECT_EQ(arm.state(), core::Lifecycle::kError);
  // the next trial configures the arm again
  arm.soft_limit_m = INFINITY;
  env.reset(rng);
  EXPECT_EQ(env.step(0.01, rng).status, StepStatus::kRunning);
  EXPECT_EQ(arm.commands_while_not_active, 0);
}

TEST(VirtualComposition, ADeviceThatFaultsEndsTheDecisionAtOnceNamingItself) {
  TaskParams task;
  task.theta0_std_deg = 0.0;
  const TimingParams timing;
  const HardwareParams hw;
  VirtualStandIns sim(task, timing, hw);
  LabArm arm(sim.arm);
  VirtualComposition env(task, timing, hw, 1, arm, sim.device, sim.plant);
  core::Rng rng(1);
  env.reset(rng);
  ASSERT_EQ(env.step(0.0, rng).status, StepStatus::kRunning);
  const int before = arm.commands;
  // the hand estimate would outlive the lost readings for a while: the fault, not the estimate, decides
  sim.device.inject_fault("the cable came out");
  const StepResult r = env.step(0.0, rng);
  EXPECT_EQ(r.status, StepStatus::kFault);
  EXPECT_EQ(r.control_steps, 0);
  EXPECT_EQ(arm.commands, before + 1);  // the period under way, and none after it
  EXPECT_EQ(env.fault(), "device: the cable came out");
  // a device stopped during the warm-up is a clear error, not a stale measurement
  try {
    struct Estopping final : Plant {
      devices::SimHapticDevice& d;
      explicit Estopping(devices::SimHapticDevice& dev) : d(dev) {}
      void begin_trial(double) override {}
      void physics_step(double, bool, core::Rng&) override { d.estop("the operator's button"); }
    } plant(sim.device);
    VirtualComposition env2(task, timing, hw, 1, arm, sim.device, plant);
    env2.reset(rng);
    ADD_FAILURE() << "a warm-up on an e-stopped device";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("the sensor faulted during the warm-up: device: the operator's button"));
  }
}

TEST(VirtualComposition, BadTimingIsAClearError) {
  const TaskParams task;
  TimingParams timing;
  timing.decision_dt_s = 0.11;  // not a whole number of 20 ms periods
  const HardwareParams hw;
  VirtualStandIns sim(task, {}, hw);
  LabArm arm(sim.arm);
  EXPECT_THAT([&] { VirtualComposition env(task, timing, hw, 1, arm, sim.device, sim.plant); },
              ::testing::ThrowsMessage<core::InputError>(
                  HasSubstr("must be a whole number of timing.control_dt_s")));
}

}  // namespace
}  // namespace vrl::envs
