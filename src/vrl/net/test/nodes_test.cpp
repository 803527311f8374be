// The nodes in one process over loopback: the networked virtual stage against the embedded
// one, and the faults of docs/protocol.md.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "vrl/envs/arm_envs.h"
#include "vrl/experiment/learn.h"
#include "vrl/net/node_thread.h"
#include "vrl/net/remote_env.h"
#include "vrl/test_util/files.h"
#include "node_state.h"

namespace vrl::net {
namespace {

using vrl::test_util::fresh_dir;
using vrl::test_util::slurp;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

struct Nodes {
  experiment::NetParams net;
  std::unique_ptr<NodeThread> robot, device, virt;
  explicit Nodes(const experiment::NetParams& n) : net(n) {
    robot = std::make_unique<NodeThread>(pb::ROBOT, net);
    device = std::make_unique<NodeThread>(pb::DEVICE, net);
    virt = std::make_unique<NodeThread>(pb::VIRTUAL, net);
  }
  RemoteOptions options() const {
    RemoteOptions o;
    o.endpoints = {robot->endpoint(), device->endpoint(), virt->endpoint(), {}};
    return o;
  }
};

experiment::Config virtual_config(int trials, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {"run.env=\"virtual\"", "run.seed=4", "run.max_trials=" + std::to_string(trials)};
  o.insert(o.end(), extra.begin(), extra.end());
  return experiment::load_config("", o);
}

TEST(RemoteEnv, ReproducesTheEmbeddedRunBitForBit) {
  const auto c = virtual_config(6);
  const auto a = fresh_dir("embedded"), b = fresh_dir("remote");
  {
    envs::VirtualEnv env(c.task, c.timing, c.hardware, static_cast<std::uint64_t>(c.run.seed));
    experiment::RunOptions o;
    o.out_dir = a.string();
    experiment::run_learning(c, env, o);
  }
  Nodes nodes(c.net);
  {
    RemoteEnv env(c, nodes.options());
    experiment::RunOptions o;
    o.out_dir = b.string();
    const auto s = experiment::run_learning(c, env, o);
    EXPECT_EQ(s.trials, 6);
    EXPECT_EQ(s.faults, 0);
  }
  for (const char* f : {"trials.csv", "model.vrlm", "trace.csv", "config.toml"}) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  EXPECT_FALSE(slurp(b / "trials.csv").empty());
  // the learner's Stop at the end leaves the arm stopped
  EXPECT_EQ(settled_state(*nodes.robot, "estopped"), "estopped");
}

TEST(RemoteEnv, ALostNodeStopsTheOthersAndEndsTheRun) {
  auto c = virtual_config(3, {"net.reply_timeout_s=1", "net.resume_timeout_s=3"});
  Nodes nodes(c.net);
  RemoteEnv env(c, nodes.options());
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  EXPECT_EQ(settled_state(*nodes.robot, "active"), "active");
  nodes.device->quit();
  const auto r = env.step(0.0, rng);
  EXPECT_EQ(r.status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), HasSubstr("the device node at tcp://127.0.0.1:"));
  EXPECT_THAT(env.fault(), HasSubstr("went silent"));
  EXPECT_EQ(settled_state(*nodes.robot, "estopped"), "estopped");
  // it does not come back: the next trial is void and the run cannot go on
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_TRUE(env.gave_up());
  EXPECT_THAT(env.fault(), HasSubstr("did not answer within 3 s"));
}

TEST(RemoteEnv, ResumesWhenTheNodeReturns) {
  auto c = virtual_config(3, {"net.reply_timeout_s=1", "net.resume_timeout_s=5"});
  Nodes nodes(c.net);
  RemoteEnv env(c, nodes.options());
  core::Rng rng(1);
  env.reset(rng);
  const int port = nodes.virt->port();
  nodes.virt->quit();
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  nodes.virt = std::make_unique<NodeThread>(pb::VIRTUAL, c.net, ServerSecurity{}, port);
  env.reset(rng);
  EXPECT_FALSE(env.gave_up());
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  EXPECT_EQ(settled_state(*nodes.robot, "active"), "active");
}

TEST(RemoteEnv, RobotRefusesASetPointOutsideItsWorkspace) {
  // the robot's own limits, not the learner's, decide
  auto c = virtual_config(1);
  experiment::NetParams robot_net = c.net;
  robot_net.x_max_m = 0.001;
  NodeThread robot(pb::ROBOT, robot_net), device(pb::DEVICE, c.net), virt(pb::VIRTUAL, c.net);
  RemoteOptions o;
  o.endpoints = {robot.endpoint(), device.endpoint(), virt.endpoint(), {}};
  RemoteEnv env(c, o);
  core::Rng rng(1);
  env.reset(rng);
  const auto r = env.step(0.02, rng);
  EXPECT_EQ(r.status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), HasSubstr("outside the workspace"));
  EXPECT_EQ(settled_state(robot, "stopped"), "stopped");
  // the next trial re-arms it
  env.reset(rng);
  EXPECT_EQ(settled_state(robot, "active"), "active");
}

TEST(RemoteEnv, RealtimeSetPointsDoNotWaitForASlowLearner) {
  auto c = virtual_config(1, {"net.clock=\"realtime\"", "net.max_overruns=1000", "net.max_data_age_s=1"});
  Nodes nodes(c.net);
  RemoteEnv env(c, nodes.options());
  core::Rng rng(1);
  env.reset(rng);
  ASSERT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  // a learning update of 70 ms: the control thread keeps its 20 ms periods meanwhile
  const auto before = env.timing().periods();
  std::this_thread::sleep_for(std::chrono::milliseconds(70));
  const auto during = env.timing().periods() - before;
  env.step(0.0, rng);
  env.stop_all("test done");
  EXPECT_GE(during, 2u);
  EXPECT_GE(env.late_decisions(), 1u);
  EXPECT_GE(env.timing().records().size(), 10u);
  for (const auto& t : env.timing().records()) EXPECT_GE(t.wake_late_s, -1e-3);
}

// a robot node with the limits `n` and a log that does not echo
struct QuietRobot {
  explicit QuietRobot(const experiment::NetParams& n = {}) : robot(n, (log.set_echo(false), log)) {}
  EventLog log{"robot"};
  RobotNode robot;
};

// a lockstep session of `cfg` opened on `robot`: "" or why it was refused
std::string open_lockstep(RobotNode& robot, const experiment::Config& cfg = {}) {
  pb::Hello h;
  h.set_config_toml(experiment::to_toml(cfg));
  h.set_clock(pb::LOCKSTEP);
  return robot.open(h);
}

TEST(RobotNode, WatchdogStopsTheArmWhenSetPointsStop) {
  experiment::NetParams n;
  n.watchdog_s = 0.05;
  QuietRobot q(n);
  auto& robot = q.robot;
  ASSERT_EQ(open_lockstep(robot), "");
  pb::Envelope req, reply;
  req.mutable_trial_start()->set_theta0_rad(0.0);
  robot.handle(req, 10.0, reply);
  EXPECT_EQ(robot.arm_state(), pb::ARM_ACTIVE);
  robot.tick(10.04);
  EXPECT_EQ(robot.arm_state(), pb::ARM_ACTIVE);
  robot.tick(10.1);
  EXPECT_EQ(robot.arm_state(), pb::ARM_STOPPED);
  EXPECT_EQ(q.log.count(), 1u);
  // no motion while stopped, and the reply says why
  pb::Envelope sp;
  sp.mutable_set_point()->set_period(1);
  robot.handle(sp, 10.2, reply);
  EXPECT_THAT(reply.robot_state().event(), HasSubstr("refused: the arm is stopped (watchdog: no set point"));
  EXPECT_EQ(reply.robot_state().truth_t_s_size(), 0);
}

// a TrialStart is input: an absurd starting angle is refused and nothing moves (issue 22 item 9)
TEST(RobotNode, AnAbsurdTrialStartIsRefusedAndNothingMoves) {
  QuietRobot q;
  auto& robot = q.robot;
  ASSERT_EQ(open_lockstep(robot), "");
  for (const double theta0 : {1e308, -1e308, std::nan(""), 2.0}) {
    pb::Envelope req, reply;
    req.mutable_trial_start()->set_theta0_rad(theta0);
    robot.handle(req, 10.0, reply);
    ASSERT_TRUE(reply.has_refused()) << theta0;
    EXPECT_THAT(reply.refused().reason(), HasSubstr("robot: cannot start the trial: TrialStart.theta0_rad = "))
        << theta0;
    EXPECT_THAT(reply.refused().reason(), HasSubstr("within ±1.5708 rad")) << theta0;
    EXPECT_NE(robot.arm_state(), pb::ARM_ACTIVE) << theta0;
  }
  // a home outside the workspace is refused too
  for (const double home : {-0.65, 0.31, std::nan(""), 1e308}) {
    pb::Envelope req, reply;
    req.mutable_trial_start()->set_theta0_rad(0.05);
    req.mutable_trial_start()->set_home_x_m(home);
    robot.handle(req, 10.0, reply);
    ASSERT_TRUE(reply.has_refused()) << home;
    EXPECT_THAT(reply.refused().reason(), HasSubstr("a home inside the workspace [")) << home;
    EXPECT_NE(robot.arm_state(), pb::ARM_ACTIVE) << home;
  }
  pb::Envelope ok, reply;
  ok.mutable_trial_start()->set_theta0_rad(0.05);
  robot.handle(ok, 10.0, reply);
  EXPECT_FALSE(reply.has_refused());
  EXPECT_EQ(robot.arm_state(), pb::ARM_ACTIVE);
}

// every set point inside the workspace, but a servo whose gain is 45 % too high carries the hand
// past its edge: the robot stops the arm and says why (issue 22 item 9)
TEST(RobotNode, AHandThatLeavesTheWorkspaceStopsTheArm) {
  experiment::NetParams n;
  n.x_max_m = 0.1;
  QuietRobot q(n);
  auto& robot = q.robot;
  experiment::Config cfg;
  cfg.hardware.arm.servo.tracking_gain_error = 0.45;
  ASSERT_EQ(open_lockstep(robot, cfg), "");
  pb::Envelope start, reply;
  start.mutable_trial_start()->set_theta0_rad(0.0);
  robot.handle(start, 0.0, reply);
  ASSERT_EQ(robot.arm_state(), pb::ARM_ACTIVE);
  const double dt = cfg.timing.control_dt_s;
  std::string event;
  double hand_x_m = 0.0;
  // ramp to 0.09 m at 0.25 m/s, then hold there: the hand heads for 1.45 * 0.09 = 0.13 m, past
  // the workspace's edge at 0.1 m and the servo's 1 cm of overshoot
  for (int k = 1; k <= 200 && robot.arm_state() == pb::ARM_ACTIVE; ++k) {
    const double x = std::min(0.09, 0.005 * k);
    pb::Envelope sp;
    sp.mutable_set_point()->set_period(k);
    sp.mutable_set_point()->set_t_s((k - 1) * dt);
    sp.mutable_set_point()->set_x_m(x);
    sp.mutable_set_point()->set_xdot_m_s(x < 0.09 ? 0.25 : 0.0);
    robot.handle(sp, k * dt, reply);
    ASSERT_TRUE(reply.has_robot_state()) << k;
    event = reply.robot_state().event();
    hand_x_m = reply.robot_state().hand_x_m();
    EXPECT_TRUE(event.empty() || robot.arm_state() != pb::ARM_ACTIVE) << k << ": " << event;
  }
  EXPECT_EQ(robot.arm_state(), pb::ARM_STOPPED);
  EXPECT_THAT(event, HasSubstr("left the workspace [-0.3, 0.1] m by more than 0.01 m"));
  EXPECT_GT(hand_x_m, 0.11);
  EXPECT_LT(hand_x_m, 0.12);
  EXPECT_GE(q.log.count(), 1u);
}

}  // namespace
}  // namespace vrl::net
