#include "vrl/envs/sim_env.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "vrl/core/check.h"
#include "vrl/core/units.h"

namespace vrl::envs {
namespace {

using ::testing::HasSubstr;

TEST(SimEnv, ResetDrawsThetaWithConfiguredSpread) {
  SimEnv env({}, {});
  core::Rng rng(11);
  double s2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const auto o = env.reset(rng);
    EXPECT_EQ(o.theta_dot_rad_s, 0.0);
    EXPECT_EQ(o.x_m, 0.0);
    s2 += o.theta_rad * o.theta_rad;
  }
  EXPECT_NEAR(std::sqrt(s2 / n), core::deg_to_rad(1.0), 0.02 * core::deg_to_rad(1.0));
}

TEST(SimEnv, OneDecisionIsOneMoveEndingAtRest) {
  TaskParams task;
  task.theta0_std_deg = 0.0;
  SimEnv env(task, {});
  core::Rng rng(1);
  env.reset(rng);
  const auto r = env.step(0.01, rng);
  EXPECT_EQ(r.status, StepStatus::kRunning);
  EXPECT_EQ(r.control_steps, 5);
  EXPECT_NEAR(r.obs.x_m, 0.01, 1e-15);
  EXPECT_EQ(r.obs.x_dot_m_s, 0.0);
  // the pendulum saw the move: positive hand acceleration first, then braking; net lean > 0
  EXPECT_NE(r.obs.theta_rad, 0.0);
}

TEST(SimEnv, PendulumFollowsEq1DrivenByThePlan) {
  TaskParams task;
  task.theta0_std_deg = 0.0;
  SimEnv env(task, {});
  core::Rng rng(1);
  env.reset(rng);
  const auto r = env.step(0.02, rng);
  // replay eq. (1) by hand with the min-jerk velocity changes
  const robot::MinJerkMove m({0, 0, 0}, 0.02, 0.1);
  tasks::PendulumState s{};
  for (int i = 0; i < 5; ++i) {
    const double a = (m.at(0.02 * (i + 1)).xdot_m_s - m.at(0.02 * i).xdot_m_s) / 0.02;
    s = tasks::step(task.pendulum, tasks::AngleIntegrator::kSemiImplicit, s, a);
  }
  // only the rounding of the accumulated time may differ
  EXPECT_NEAR(r.obs.theta_rad, s.theta_rad, 1e-15);
  EXPECT_NEAR(r.obs.theta_dot_rad_s, s.theta_dot_rad_s, 1e-15);
}

TEST(SimEnv, FailsWhenTheHandLeavesTheRegion) {
  TaskParams task;
  task.theta0_std_deg = 0.0;
  SimEnv env(task, {});
  core::Rng rng(1);
  env.reset(rng);
  StepResult r;
  int decisions = 0;
  do {
    r = env.step(0.05, rng);
    ++decisions;
  } while (r.status == StepStatus::kRunning && decisions < 100);
  EXPECT_EQ(r.status, StepStatus::kFailed);
  EXPECT_TRUE(std::abs(r.obs.x_m) > 0.15 || std::abs(r.obs.theta_rad) > core::deg_to_rad(12));
}

TEST(SimEnv, TwentyMillisecondDecisionsBlendMoves) {
  TaskParams task;
  task.theta0_std_deg = 0.0;
  TimingParams t;
  t.decision_dt_s = 0.02;
  SimEnv env(task, t);
  core::Rng rng(1);
  env.reset(rng);
  const auto r = env.step(0.01, rng);
  EXPECT_EQ(r.control_steps, 1);
  EXPECT_GT(r.obs.x_dot_m_s, 0.0);  // mid-move: the hand is not at rest
}

TEST(Timing, RejectsPeriodsThatDoNotDivide) {
  TimingParams t;
  t.decision_dt_s = 0.03;
  EXPECT_THAT([&] { validate(t); }, ::testing::ThrowsMessage<core::InputError>(HasSubstr(
                                        "timing.decision_dt_s (0.030000 s) must be a whole number of timing.control_dt_s")));
  t = {};
  t.physics_dt_s = 0.003;
  EXPECT_THAT([&] { validate(t); }, ::testing::ThrowsMessage<core::InputError>(
                                        HasSubstr("must be a whole number of timing.physics_dt_s")));
  TaskParams task;
  task.pendulum.dt_s = 0.01;
  EXPECT_THAT([&] { SimEnv env(task, {}); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("pendulum.dt_s (0.010000 s) must equal timing.control_dt_s")));
}

}  // namespace
}  // namespace vrl::envs
