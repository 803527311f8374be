// The hardware interfaces' network clients (RemoteArm, RemoteDevice, RemoteTracker) inside the
// embedded compositions, against nodes served in this process: the same run as the stand-ins give,
// the checks a client makes before anything moves, and a node that goes silent.

#include "vrl/net/remote_hardware.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vrl/envs/arm_envs.h"
#include "vrl/experiment/learn.h"
#include "vrl/net/node_thread.h"
#include "vrl/test_util/files.h"

namespace vrl::net {
namespace {

using ::testing::HasSubstr;
using vrl::test_util::fresh_dir;
using vrl::test_util::slurp;
namespace fs = std::filesystem;

experiment::Config stage_config(const char* env, int trials, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {std::string("run.env=\"") + env + "\"", "run.seed=4",
                                "run.max_trials=" + std::to_string(trials)};
  o.insert(o.end(), extra.begin(), extra.end());
  return experiment::load_config("", o);
}

// a robot node and one sensor node, and the clients of both over one context
struct NodeClients {
  experiment::Config c;
  NodeThread robot;
  std::unique_ptr<NodeThread> sensor;
  zmq::context_t ctx{1};
  NodeSession robot_session, sensor_session;
  RemoteArm arm;
  NodeClients(const experiment::Config& cfg, pb::Role sensor_role)
      : c(cfg),
        robot(pb::ROBOT, c.net),
        sensor(std::make_unique<NodeThread>(sensor_role, c.net)),
        robot_session(ctx, pb::ROBOT, robot.endpoint(), {}, session_settings(c)),
        sensor_session(ctx, sensor_role, sensor->endpoint(), {}, session_settings(c)),
        arm(robot_session, client_options(c)) {}
  std::uint64_t seed() const { return static_cast<std::uint64_t>(c.run.seed); }
};

// a learning run of `env` into `dir`
experiment::RunSummary learn_into(const fs::path& dir, const experiment::Config& c,
                                  envs::Env& env) {
  experiment::RunOptions o;
  o.out_dir = dir.string();
  return experiment::run_learning(c, env, o);
}

void expect_same_run_files(const fs::path& a, const fs::path& b) {
  for (const char* f : {"trials.csv", "model.vrlm", "trace.csv", "config.toml"}) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
}

TEST(RemoteHardware, TheVirtualCompositionOverNodeClientsIsTheEmbeddedRun) {
  const auto c = stage_config("virtual", 5);
  const auto a = fresh_dir("embedded"), b = fresh_dir("clients");
  {
    envs::VirtualEnv env(c.task, c.timing, c.hardware, static_cast<std::uint64_t>(c.run.seed));
    learn_into(a, c, env);
  }
  NodeClients n(c, pb::DEVICE);
  RemoteDevice device(n.sensor_session, client_options(c));
  NodePlant plant(n.arm, &device, nullptr);
  {
    envs::VirtualComposition env(c.task, c.timing, c.hardware, n.seed(), n.arm, device, plant);
    const auto s = learn_into(b, c, env);
    EXPECT_EQ(s.trials, 5);
    EXPECT_EQ(s.faults, 0);
  }
  expect_same_run_files(a, b);
  EXPECT_GT(slurp(b / "trace.csv").size(), 100u);
  EXPECT_EQ(n.sensor_session.stats().rejected_readings, 0u);
  EXPECT_GT(n.sensor_session.stats().requests, 100u);
}

TEST(RemoteHardware, TheRealCompositionOverNodeClientsIsTheEmbeddedRun) {
  const auto c = stage_config("real", 5);
  const auto a = fresh_dir("embedded"), b = fresh_dir("clients");
  {
    envs::RealEnv env(c.task, c.timing, c.hardware, static_cast<std::uint64_t>(c.run.seed));
    learn_into(a, c, env);
  }
  NodeClients n(c, pb::TRACKER);
  RemoteTracker tracker(n.sensor_session, client_options(c));
  NodePlant plant(n.arm, nullptr, &tracker);
  {
    envs::RealComposition env(c.task, c.timing, c.hardware, n.seed(), n.arm, tracker, plant);
    const auto s = learn_into(b, c, env);
    EXPECT_EQ(s.trials, 5);
    EXPECT_EQ(s.faults, 0);
  }
  expect_same_run_files(a, b);
  EXPECT_EQ(n.sensor_session.stats().rejected_frames, 0u);
}

TEST(RemoteHardware, TheArmSendsNothingItWouldRefuse) {
  const auto c = stage_config("virtual", 1);
  NodeClients n(c, pb::DEVICE);
  RemoteArm& arm = n.arm;
  // before configure() there is no session: a set point is a fault, and nothing is sent
  arm.command({0.0, 1, {0.0, 0.0, 0.0}});
  EXPECT_EQ(arm.state(), core::Lifecycle::kError);
  EXPECT_THAT(std::string(arm.error()), HasSubstr("not active"));
  EXPECT_EQ(n.robot_session.stats().requests, 0u);
  arm.configure();
  ASSERT_EQ(arm.state(), core::Lifecycle::kInactive) << arm.error();
  arm.activate(0.0);
  ASSERT_EQ(arm.state(), core::Lifecycle::kActive) << arm.error();
  const auto sent = n.robot_session.stats().requests;
  arm.command({0.0, 1, {0.0, 0.0, 0.0}});
  ASSERT_EQ(arm.state(), core::Lifecycle::kActive) << arm.error();
  EXPECT_EQ(n.robot_session.stats().requests, sent + 1);
  EXPECT_TRUE(arm.measure().valid);
  EXPECT_NEAR(arm.measure().t_s, c.timing.control_dt_s, 1e-12);
  // a repeated sequence number and a non-finite target are refused here, before the wire
  arm.command({0.02, 1, {0.0, 0.0, 0.0}});
  EXPECT_EQ(arm.state(), core::Lifecycle::kError);
  EXPECT_THAT(std::string(arm.error()), HasSubstr("sequence did not increase"));
  EXPECT_FALSE(arm.measure().valid);
  arm.configure();
  arm.activate(0.0);
  ASSERT_EQ(arm.state(), core::Lifecycle::kActive) << arm.error();
  const auto before = n.robot_session.stats().requests;
  arm.command({0.0, 1, {std::nan(""), 0.0, 0.0}});
  EXPECT_THAT(std::string(arm.error()), HasSubstr("not finite"));
  EXPECT_EQ(n.robot_session.stats().requests, before);
  // the node's own safety refusal comes back as the arm's fault, with the node's reason
  arm.configure();
  arm.activate(0.0);
  arm.command({0.0, 1, {5.0, 0.0, 0.0}});
  EXPECT_EQ(arm.state(), core::Lifecycle::kError);
  EXPECT_THAT(std::string(arm.error()), HasSubstr("robot: "));
  // an e-stop reaches the node
  arm.estop("the operator's button");
  EXPECT_EQ(arm.state(), core::Lifecycle::kEstopped);
  EXPECT_FALSE(n.robot_session.up());
}

TEST(RemoteHardware, ASilentDeviceNodeFaultsTheTrialByName) {
  const auto c = stage_config("virtual", 3, {"net.reply_timeout_s=1", "net.resume_timeout_s=3"});
  NodeClients n(c, pb::DEVICE);
  RemoteDevice device(n.sensor_session, client_options(c));
  NodePlant plant(n.arm, &device, nullptr);
  envs::VirtualComposition env(c.task, c.timing, c.hardware, n.seed(), n.arm, device, plant);
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  const std::string endpoint = n.sensor->endpoint();
  n.sensor.reset();  // the device node is gone
  const auto r = env.step(0.0, rng);
  EXPECT_EQ(r.status, envs::StepStatus::kFault);
  EXPECT_THAT(std::string(env.fault()),
              HasSubstr("device: the device node at " + endpoint + " went silent"));
  EXPECT_EQ(device.state(), core::Lifecycle::kError);
  // it does not come back: the next trial cannot start, and says why
  try {
    env.reset(rng);
    ADD_FAILURE() << "reset without the device node";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("device: the device node at " + endpoint + " did not answer within 3 s"));
  }
}

TEST(RemoteHardware, ASilentRobotNodeFaultsTheTrialByName) {
  const auto c = stage_config("real", 3, {"net.reply_timeout_s=1", "net.resume_timeout_s=3"});
  auto n = std::make_unique<NodeClients>(c, pb::TRACKER);
  RemoteTracker tracker(n->sensor_session, client_options(c));
  NodePlant plant(n->arm, nullptr, &tracker);
  envs::RealComposition env(c.task, c.timing, c.hardware, n->seed(), n->arm, tracker, plant);
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  const std::string endpoint = n->robot.endpoint();
  n->robot.quit();  // the robot node is gone
  const auto r = env.step(0.0, rng);
  EXPECT_EQ(r.status, envs::StepStatus::kFault);
  EXPECT_THAT(std::string(env.fault()),
              HasSubstr("arm: the robot node at " + endpoint + " went silent"));
}

}  // namespace
}  // namespace vrl::net
