// The real stage across the network in one process over loopback: the robot node carrying the
// pole and the tracker node, against the embedded envs::RealEnv; and the tracker's faults.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <thread>

#include "vrl/envs/arm_envs.h"
#include "vrl/experiment/learn.h"
#include "vrl/net/node_thread.h"
#include "vrl/net/remote_env.h"
#include "vrl/test_util/files.h"
#include "node_state.h"

namespace vrl::net {
namespace {

using vrl::test_util::slurp;
using vrl::test_util::fresh_dir;

using ::testing::HasSubstr;
namespace fs = std::filesystem;




experiment::Config real_config(int trials, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {"run.env=\"real\"", "run.seed=4", "run.max_trials=" + std::to_string(trials)};
  o.insert(o.end(), extra.begin(), extra.end());
  return experiment::load_config("", o);
}

RemoteOptions real_options(const std::string& robot, const std::string& tracker) {
  RemoteOptions o;
  o.endpoints.robot = robot;
  o.endpoints.tracker = tracker;
  return o;
}

TEST(RemoteEnvReal, ReproducesTheEmbeddedRunBitForBit) {
  const auto c = real_config(6);
  const auto a = fresh_dir("embedded"), b = fresh_dir("remote");
  {
    envs::RealEnv env(c.task, c.timing, c.hardware, static_cast<std::uint64_t>(c.run.seed));
    experiment::RunOptions o;
    o.out_dir = a.string();
    experiment::run_learning(c, env, o);
  }
  NodeThread robot(pb::ROBOT, c.net), tracker(pb::TRACKER, c.net);
  {
    RemoteEnv env(c, real_options(robot.endpoint(), tracker.endpoint()));
    EXPECT_EQ(env.name(), "real");
    experiment::RunOptions o;
    o.out_dir = b.string();
    const auto s = experiment::run_learning(c, env, o);
    EXPECT_EQ(s.trials, 6);
    EXPECT_EQ(s.faults, 0);
    for (const auto& l : env.link_stats()) EXPECT_EQ(l.rejected_frames, 0u) << l.role;
  }
  for (const char* f : {"trials.csv", "model.vrlm", "trace.csv", "config.toml"}) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  EXPECT_GT(slurp(b / "trace.csv").size(), 100u);
  EXPECT_EQ(settled_state(robot, "estopped"), "estopped");
}

TEST(RemoteEnvReal, ASilentTrackerStopsTheRobotAndEndsTheRun) {
  auto c = real_config(3, {"net.reply_timeout_s=1", "net.resume_timeout_s=3"});
  NodeThread robot(pb::ROBOT, c.net);
  auto tracker = std::make_unique<NodeThread>(pb::TRACKER, c.net);
  RemoteEnv env(c, real_options(robot.endpoint(), tracker->endpoint()));
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  EXPECT_EQ(settled_state(robot, "active"), "active");
  tracker->quit();
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), HasSubstr("the tracker node at tcp://127.0.0.1:"));
  EXPECT_THAT(env.fault(), HasSubstr("went silent"));
  // the robot made its safe stop
  EXPECT_EQ(settled_state(robot, "estopped"), "estopped");
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_TRUE(env.gave_up());
  EXPECT_THAT(env.fault(), HasSubstr("the tracker node at tcp://127.0.0.1:"));
  EXPECT_THAT(env.fault(), HasSubstr("did not answer within 3 s"));
}

// a tracker that corrupts its frames: one repeated, one visible with a NaN, one from the future
class BadTracker final : public NodeLogic {
 public:
  explicit BadTracker(EventLog& log) : inner_(log) {}
  pb::Role role() const override { return pb::TRACKER; }
  std::string open(const pb::Hello& h) override { return inner_.open(h); }
  void stop(std::string_view reason) override { inner_.stop(reason); }
  std::string_view state() const override { return inner_.state(); }
  std::uint32_t min_protocol() const override { return inner_.min_protocol(); }
  void handle(const pb::Envelope& req, double now_s, pb::Envelope& reply) override {
    inner_.handle(req, now_s, reply);
    if (!reply.has_tracker_frames() || reply.tracker_frames().frames_size() == 0) return;
    auto* frames = reply.mutable_tracker_frames()->mutable_frames();
    ++periods_;
    if (periods_ == 8) *frames->Add() = frames->Get(0);  // a duplicate
    if (periods_ == 9) frames->Mutable(0)->mutable_tip()->set_x_m(std::numeric_limits<double>::quiet_NaN());
    if (periods_ == 10) {
      auto* f = frames->Add();
      *f = frames->Get(frames->size() - 2);
      f->set_frame_seq(f->frame_seq() + 1000);
      f->set_t_capture_s(f->t_capture_s() + 5.0);
    }
  }

 private:
  TrackerNode inner_;
  int periods_ = 0;
};

TEST(RemoteEnvReal, MalformedTrackerFramesAreRejectedAndCounted) {
  const auto c = real_config(1);
  NodeThread robot(pb::ROBOT, c.net);
  zmq::context_t ctx(1);
  EventLog tracker_log("tracker");
  tracker_log.set_echo(false);
  BadTracker bad(tracker_log);
  Server server(ctx, "127.0.0.1", 0, ServerSecurity{}, 65536);
  std::atomic<bool> quit{false};
  std::thread serving([&] {
    ServeOptions o;
    o.quit = &quit;
    o.poll_s = 0.01;
    serve(server, bad, tracker_log, o);
  });
  EventLog log("learner");
  log.set_echo(false);
  const auto events = fresh_dir("events");
  fs::create_directories(events);
  log.open((events / "events.log").string());
  auto o = real_options(robot.endpoint(), server.endpoint());
  o.log = &log;
  {
    RemoteEnv env(c, o);
    core::Rng rng(1);
    env.reset(rng);
    // the bad frames come in the first decision after the warm-up; none reaches the estimator
    for (int i = 0; i < 3; ++i) ASSERT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
    std::uint64_t rejected = 0;
    for (const auto& l : env.link_stats()) {
      if (l.role == "tracker") rejected = l.rejected_frames;
    }
    EXPECT_EQ(rejected, 3u);
  }
  quit = true;
  serving.join();
  const auto text = slurp(events / "events.log");
  EXPECT_THAT(text, HasSubstr("rejected a tracker frame (1 so far): tracker frame"));
  EXPECT_THAT(text, HasSubstr("is not newer than frame"));
  EXPECT_THAT(text, HasSubstr("a visible marker has a non-finite coordinate"));
  EXPECT_THAT(text, HasSubstr("after the period's end"));
}

// issue 21 (7): a tracker whose stamps are 5 s old: the learner refuses its frames before any set
// point follows from them, naming the tracker; the robot's own age check never has to
class OldTracker final : public NodeLogic {
 public:
  explicit OldTracker(EventLog& log) : inner_(log) {}
  pb::Role role() const override { return pb::TRACKER; }
  std::string open(const pb::Hello& h) override { return inner_.open(h); }
  void stop(std::string_view reason) override { inner_.stop(reason); }
  std::string_view state() const override { return inner_.state(); }
  std::uint32_t min_protocol() const override { return inner_.min_protocol(); }
  void handle(const pb::Envelope& req, double now_s, pb::Envelope& reply) override {
    inner_.handle(req, now_s, reply);
    if (reply.has_tracker_frames()) {
      auto* tf = reply.mutable_tracker_frames();
      tf->set_source_stamp_s(tf->source_stamp_s() - 5.0);
    }
  }

 private:
  TrackerNode inner_;
};

TEST(RemoteEnvReal, FramesSecondsOldVoidTheTrialBeforeAnySetPointNamingTheTracker) {
  for (const std::string clock : {"lockstep", "realtime"}) {
    SCOPED_TRACE(clock);
    const auto c = real_config(1, {"net.clock=\"" + clock + "\"", "net.max_overruns=1000"});
    NodeThread robot(pb::ROBOT, c.net);
    const auto dir = fresh_dir("old_frames_" + clock);
    fs::create_directories(dir);
    robot.log().open((dir / "robot.log").string());
    zmq::context_t ctx(1);
    EventLog tracker_log("tracker");
    tracker_log.set_echo(false);
    OldTracker old(tracker_log);
    Server server(ctx, "127.0.0.1", 0, ServerSecurity{}, 65536);
    std::atomic<bool> quit{false};
    std::thread serving([&] {
      ServeOptions o;
      o.quit = &quit;
      o.poll_s = 0.01;
      serve(server, old, tracker_log, o);
    });
    {
      RemoteEnv env(c, real_options(robot.endpoint(), server.endpoint()));
      core::Rng rng(1);
      env.reset(rng);
      EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
      // 5 s less the request's own delay, give or take the clock offset's error
      EXPECT_THAT(env.fault(), ::testing::ContainsRegex("^tracker: frames are (4\\.9[0-9]|5\\.0[0-9]) s old when "
                                                        "asked for \\(source_stamp_s; limit 0\\.1 s"));
      env.stop_all("test done");
    }
    quit = true;
    serving.join();
    EXPECT_THAT(slurp(dir / "robot.log"), ::testing::Not(HasSubstr("stale data")));
    fs::remove_all(dir);
  }
}

TEST(TrackerNode, RefusesAVersion1SessionByName) {
  experiment::NetParams n;
  NodeThread tracker(pb::TRACKER, n);
  zmq::context_t ctx;
  Client client(ctx, tracker.endpoint(), ClientSecurity{}, 65536);
  pb::Envelope e;
  auto* h = e.mutable_hello();
  h->set_protocol_min(1);
  h->set_protocol_max(1);
  h->set_role(pb::LEARNER);
  h->set_expect(pb::TRACKER);
  h->set_config_toml(experiment::to_toml(real_config(1)));
  const auto* r = client.request(e, 2.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_refused());
  EXPECT_EQ(r->refused().reason(), "protocol version mismatch: the peer speaks versions 1..1, this node speaks 2..2");
}

}  // namespace
}  // namespace vrl::net
