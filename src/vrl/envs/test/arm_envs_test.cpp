#include "vrl/envs/arm_envs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/units.h"
#include "vrl/envs/control_loop.h"

namespace vrl::envs {
namespace {

using ::testing::HasSubstr;

// the per-period rules the embedded and the networked loops share
TEST(ControlLoop, PerPeriodRules) {
  EXPECT_EQ(warmup_periods(0.1, 0.02), 5);
  EXPECT_EQ(warmup_periods(0.0, 0.02), 1);  // the sensors always run one period first
  robot::HandPlanner plan(0.1);
  plan.decide(0.01);
  const auto t = period_target(plan, 0.02);
  EXPECT_EQ(t.x_m, plan.at().x_m);
  EXPECT_DOUBLE_EQ(t.xdot_m_s, (plan.at(0.02).x_m - plan.at().x_m) / 0.02);
  EXPECT_EQ(t.xddot_m_s2, 0.0);
  const tasks::FailureRegion region;
  const char* why = nullptr;
  EXPECT_EQ(period_outcome(true, {0.0, 0.0, 0.0, 0.0}, region, why), StepStatus::kRunning);
  EXPECT_EQ(period_outcome(true, {1.0, 0.0, 0.0, 0.0}, region, why), StepStatus::kFailed);
  EXPECT_EQ(why, nullptr);
  EXPECT_EQ(period_outcome(false, {0.0, 0.0, 0.0, 0.0}, region, why), StepStatus::kFault);
  EXPECT_THAT(why, HasSubstr("measurement became invalid"));
}

// A composition of one's own pieces, as docs/hardware.md describes it: the step loop reaches the
// arm and the world only through robot::Arm and Plant.
struct CountingPlant final : Plant {
  int holds = 0, steps = 0;
  double theta0 = 1.0;
  std::vector<std::pair<std::int64_t, bool>> periods;  // each begin_period's index and hold
  void begin_trial(double theta0_rad) override { theta0 = theta0_rad; }
  void begin_period(std::int64_t index, double t0, double t1, bool hold) override {
    EXPECT_NEAR(t1 - t0, 0.02, 1e-12);
    periods.emplace_back(index, hold);
  }
  void physics_step(double, bool hold, core::Rng&) override { ++(hold ? holds : steps); }
};

class OwnEnv final : public ArmEnvBase {
 public:
  OwnEnv(robot::Arm& arm, Plant& plant) : ArmEnvBase({}, {}, {}, 1, arm, plant), arm_(arm) {}
  std::string_view name() const override { return "own"; }
  int delivered = 0;

 private:
  void begin(double, core::Rng&) override {}
  void deliver(double) override { ++delivered; }
  bool measure(double, Observation& obs, double& x_measured_m) override {
    const auto m = arm_.measure();
    obs = {0.0, 0.0, m.hand.x_m, m.hand.xdot_m_s};
    x_measured_m = m.hand.x_m;
    return m.valid;
  }
  robot::Arm& arm_;
};

TEST(ArmEnvBase, RunsAnyArmAndPlantThroughTheInterfaces) {
  robot::IdealArm arm;
  CountingPlant plant;
  OwnEnv env(arm, plant);
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(arm.state(), core::Lifecycle::kActive);
  EXPECT_NE(plant.theta0, 1.0);  // the trial's angle went to the plant
  EXPECT_EQ(plant.holds, 5 * 20);  // 0.1 s of warm-up: 5 periods of 20 held physics steps
  auto r = env.step(0.01, rng);
  EXPECT_EQ(r.status, StepStatus::kRunning);
  EXPECT_EQ(r.control_steps, 5);
  EXPECT_EQ(plant.steps, 5 * 20);
  EXPECT_EQ(env.delivered, 10 * 20);
  // every period is announced before its physics: the warm-up's held ones at -4 ... 0, then 1 ... 5
  const std::vector<std::pair<std::int64_t, bool>> announced = {{-4, true}, {-3, true}, {-2, true}, {-1, true},
                                                                {0, true},  {1, false}, {2, false}, {3, false},
                                                                {4, false}, {5, false}};
  EXPECT_EQ(plant.periods, announced);
  EXPECT_GT(r.obs.x_m, 0.0);
  // an arm that stops voids the trial with its reason, and nothing more is stepped
  arm.estop("the operator's button");
  r = env.step(0.0, rng);
  EXPECT_EQ(r.status, StepStatus::kFault);
  EXPECT_EQ(r.control_steps, 0);
  EXPECT_EQ(env.fault(), "arm: the operator's button");
  EXPECT_EQ(plant.steps, 5 * 20);
  // the next trial configures it again
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, StepStatus::kRunning);
}

TaskParams still_task() {
  TaskParams t;
  t.theta0_std_deg = 0.0;
  return t;
}

TEST(VirtualEnv, HandReachesTheMoveTargetThroughTheServo) {
  VirtualEnv env(still_task(), {}, {});
  core::Rng rng(1);
  env.reset(rng);
  StepResult r = env.step(0.01, rng);
  for (int i = 0; i < 4; ++i) r = env.step(0.0, rng);  // hold for 0.4 s
  EXPECT_EQ(r.status, StepStatus::kRunning);
  // measured through the device: within its noise and resolution of the 1 cm target
  EXPECT_NEAR(r.obs.x_m, 0.01, 2e-4);
  EXPECT_NEAR(r.obs.x_dot_m_s, 0.0, 0.01);
}

TEST(VirtualEnv, ArmLagDelaysTheHandBehindThePlan) {
  // with the servo's delay and finite bandwidth the hand is still moving when the 100 ms move
  // of the plan has ended, unlike the ideal robot of `sim`
  VirtualEnv env(still_task(), {}, {});
  core::Rng rng(1);
  env.reset(rng);
  const auto r = env.step(0.02, rng);
  EXPECT_LT(r.obs.x_m, 0.02 - 1e-3);
  EXPECT_GT(r.obs.x_dot_m_s, 0.02);
}

TEST(VirtualEnv, PendulumIsEq1DrivenByTheMeasuredHand) {
  // at rest with the hand still and theta0 = 0 the virtual pendulum stays upright
  VirtualEnv env(still_task(), {}, {});
  core::Rng rng(2);
  env.reset(rng);
  StepResult r;
  for (int i = 0; i < 5; ++i) r = env.step(0.0, rng);
  EXPECT_LT(std::abs(r.obs.theta_rad), 1e-3);  // only device noise drives it
  // a move to +x tilts the pendulum to theta > 0 first (positive acceleration raises theta)
  VirtualEnv env2(still_task(), {}, {});
  env2.reset(rng);
  const auto r2 = env2.step(0.02, rng);
  EXPECT_GT(r2.obs.theta_dot_rad_s, 0.0);
}

TEST(RealEnv, EstimatedStateTracksTheTruePole) {
  TaskParams task;
  task.theta0_std_deg = 2.0;
  RealEnv env(task, {}, {});
  core::Rng rng(5);
  double worst = 0.0;
  for (int trial = 0; trial < 3; ++trial) {
    env.reset(rng);
    for (int i = 0; i < 8; ++i) {
      const auto r = env.step(0.0, rng);
      worst = std::max(worst, std::abs(r.obs.theta_rad - env.true_theta_rad()));
      if (r.status != StepStatus::kRunning) break;
    }
  }
  EXPECT_LT(worst, core::deg_to_rad(0.5));
}

TEST(RealEnv, UncontrolledPoleFallsAtTheSmallAngleRate) {
  // the MuJoCo pole, seen through the tracker, leaves the 12 degree region in about the time
  // eq. (1) predicts from 1 degree: theta(t) ~ theta0 cosh(sqrt(g/l) t) gives ~0.95 s
  TaskParams task = still_task();
  RealEnv env(task, {}, {});
  core::Rng rng(1);
  env.reset(rng);
  // tilt by a first small move, then hold still
  int steps = 0;
  StepResult r = env.step(-0.004, rng);
  steps += r.control_steps;
  while (r.status == StepStatus::kRunning && steps < 500) {
    r = env.step(0.0, rng);
    steps += r.control_steps;
  }
  EXPECT_EQ(r.status, StepStatus::kFailed);
  EXPECT_GT(steps * 0.02, 0.5);
  EXPECT_LT(steps * 0.02, 3.0);
}

TEST(ArmEnvs, BadHardwareParamsAreClearErrors) {
  HardwareParams hw;
  hw.arm.pole.mass_kg = -1.0;
  EXPECT_THAT([&] { RealEnv env(still_task(), {}, hw); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("pole.mass_kg must be > 0")));
  hw = {};
  hw.tracker.rate_hz = 0.0;
  EXPECT_THAT([&] { RealEnv env(still_task(), {}, hw); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("tracker.rate_hz must be > 0")));
  hw = {};
  hw.arm.model_path = "/no/such/model.xml";
  EXPECT_THAT([&] { VirtualEnv env(still_task(), {}, hw); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("/no/such/model.xml")));
}

TEST(ArmEnvs, NoCommandFromAnInvalidAction) {
  VirtualEnv env(still_task(), {}, {});
  core::Rng rng(1);
  env.reset(rng);
  const auto r = env.step(std::nan(""), rng);
  EXPECT_EQ(r.status, StepStatus::kFault);
  EXPECT_EQ(r.control_steps, 0);
  EXPECT_EQ(env.fault(), "action is not finite");
}

TEST(ArmEnvs, TrackerThatGoesSilentFaultsTheTrial) {
  HardwareParams hw;
  hw.tracker.dropout_prob = 0.95;  // almost every marker lost
  RealEnv env(still_task(), {}, hw);
  core::Rng rng(1);
  bool faulted = false;
  try {
    env.reset(rng);
    for (int i = 0; i < 50 && !faulted; ++i) faulted = env.step(0.0, rng).status == StepStatus::kFault;
  } catch (const core::InputError& e) {
    faulted = std::string(e.what()).find("no valid measurement") != std::string::npos;
  }
  EXPECT_TRUE(faulted);
}

}  // namespace
}  // namespace vrl::envs
