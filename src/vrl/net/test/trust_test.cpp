// What a node or a learner must not take from a peer: a session whose replies cannot be sent,
// a Stop reason that outgrows a reply, a model file of the client's choosing, device readings
// that break their order or come from the future, replayed replies, and floods of refused
// CURVE handshakes in the log.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <regex>
#include <sstream>
#include <thread>

#include "vrl/experiment/learn.h"
#include "vrl/net/node_thread.h"
#include "vrl/net/remote_env.h"
#include "vrl/physics/arm_world.h"
#include "vrl/test_util/files.h"

namespace vrl::net {
namespace {

using vrl::test_util::slurp;

using ::testing::HasSubstr;
using ::testing::Not;
namespace fs = std::filesystem;


// a fresh, existing folder for a test's files
fs::path made_dir(const std::string& name) {
  const auto p = vrl::test_util::fresh_dir("trust_" + name);
  fs::create_directories(p);
  return p;
}

experiment::Config config(std::vector<std::string> o) { return experiment::load_config("", o); }

pb::Envelope hello_for(const experiment::Config& c, pb::Role expect) {
  pb::Envelope e;
  auto* h = e.mutable_hello();
  h->set_protocol_min(kProtocolMinVersion);
  h->set_protocol_max(kProtocolVersion);
  h->set_role(pb::LEARNER);
  h->set_expect(expect);
  h->set_clock(pb::LOCKSTEP);
  h->set_config_toml(experiment::to_toml(c));
  return e;
}

// ---------------------------------------------------------------------------------------
// item: a session whose replies would not fit a frame

TEST(RobotNode, RefusesASessionWhoseRepliesWouldNotFitAFrame) {
  EventLog log("robot");
  log.set_echo(false);
  // 1000 physics steps per period with the pole's markers: about 74 KB per RobotState
  const auto c = config({"run.env=\"real\"", "timing.physics_dt_s=0.00002"});
  RobotNode robot(experiment::NetParams{}, log);
  const auto why = robot.open(hello_for(c, pb::ROBOT).hello());
  EXPECT_THAT(why, HasSubstr("robot cannot start the run: its replies would take up to"));
  EXPECT_THAT(why, HasSubstr("1000 physics steps of 2e-05 s per 0.02 s control period, with the pole's marker truth"));
  EXPECT_THAT(why, HasSubstr("more than the frame limit of 65536 bytes (net.max_message_bytes"));
  // the default run fits
  EXPECT_EQ(robot.open(hello_for(config({"run.env=\"real\""}), pb::ROBOT).hello()), "");
}

TEST(RobotNode, AnOversizedSessionIsRefusedOverTheWireAndTheNodeLivesOn) {
  experiment::NetParams n;
  NodeThread robot(pb::ROBOT, n);
  zmq::context_t ctx;
  Client client(ctx, robot.endpoint(), ClientSecurity{}, 65536);
  auto h = hello_for(config({"run.env=\"real\"", "timing.physics_dt_s=0.00002"}), pb::ROBOT);
  const auto* r = client.request(h, 5.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_refused());
  EXPECT_THAT(r->refused().reason(), HasSubstr("more than the frame limit of 65536 bytes"));
  pb::Envelope beat;
  beat.mutable_heartbeat();
  r = client.request(beat, 5.0);
  ASSERT_NE(r, nullptr);
  EXPECT_TRUE(r->has_ack());
}

TEST(RobotNode, ALongStopReasonDoesNotOutgrowTheReplies) {
  experiment::NetParams n;
  NodeThread robot(pb::ROBOT, n);
  zmq::context_t ctx;
  Client client(ctx, robot.endpoint(), ClientSecurity{}, 65536);
  // a Stop that just fits a frame; the robot quotes its reason in every later refusal
  pb::Envelope stop;
  stop.mutable_stop()->set_reason(std::string(65480, 'r'));
  const auto* r = client.request(stop, 5.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_ack());
  auto h = hello_for(config({}), pb::ROBOT);
  r = client.request(h, 5.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_welcome());
  client.set_protocol(r->welcome().protocol());
  pb::Envelope sp;
  sp.set_session(r->welcome().session());
  sp.mutable_set_point()->set_period(1);
  r = client.request(sp, 5.0);
  ASSERT_NE(r, nullptr);
  ASSERT_TRUE(r->has_robot_state());
  EXPECT_THAT(r->robot_state().event(), HasSubstr("refused: the arm is inactive (stop requested: rrr"));
  EXPECT_LT(r->robot_state().event().size(), 4096u);
}

// ---------------------------------------------------------------------------------------
// item: the robot opens only its own model

TEST(RobotNode, OpensOnlyItsOwnModelAndRefusesAnyOtherPathAlike) {
  EventLog log("robot");
  log.set_echo(false);
  RobotNode robot(experiment::NetParams{}, log);
  // the learner's config as sent: a path the learner's own checks would not have let through
  const auto hello_naming = [](const std::string& path) {
    auto e = hello_for(config({}), pb::ROBOT);
    std::string text = e.hello().config_toml();
    const std::string empty = "model_path = ''";
    text.replace(text.find(empty), empty.size(), "model_path = '" + path + "'");
    e.mutable_hello()->set_config_toml(text);
    return e;
  };
  const auto refusal = [&](const std::string& path) {
    auto why = robot.open(hello_naming(path).hello());
    // the same sentence whatever the path names: an existing file, a missing one, a folder
    const auto at = why.find(path);
    if (at != std::string::npos) why.replace(at, path.size(), "PATH");
    return why;
  };
  const auto missing = refusal("/no/such/model.xml");
  EXPECT_THAT(missing, HasSubstr("arm.model_path 'PATH' is not this robot node's model (it uses the bundled model)"));
  EXPECT_EQ(refusal("/etc/passwd"), missing);
  EXPECT_EQ(refusal("/"), missing);
  // the bundled model by name is not the node's either unless it was told so
  const auto bundled = physics::bundled_model_path(false);
  EXPECT_EQ(refusal(bundled), missing);
  RobotNode told(experiment::NetParams{}, log, bundled);
  EXPECT_EQ(told.open(hello_naming(bundled).hello()), "");
  // and an empty path means the node's own
  EXPECT_EQ(robot.open(hello_for(config({}), pb::ROBOT).hello()), "");
}

// ---------------------------------------------------------------------------------------
// item: device readings get the checks tracker frames get; replies must count up

// a device whose replies the test spoils, period by period
class TamperedDevice final : public NodeLogic {
 public:
  using Tamper = std::function<void(std::int64_t period, pb::Envelope& reply)>;
  TamperedDevice(EventLog& log, Tamper t) : inner_(log), tamper_(std::move(t)) {}
  pb::Role role() const override { return pb::DEVICE; }
  std::string open(const pb::Hello& h) override { return inner_.open(h); }
  void stop(std::string_view reason) override { inner_.stop(reason); }
  std::string_view state() const override { return inner_.state(); }
  void handle(const pb::Envelope& req, double now_s, pb::Envelope& reply) override {
    inner_.handle(req, now_s, reply);
    if (req.has_device_input() && reply.has_device_reading()) tamper_(req.device_input().period(), reply);
  }

 private:
  DeviceNode inner_;
  Tamper tamper_;
};

// the virtual stage with a tampered device, its learner logging into DIR/events.log
struct TamperedSet {
  experiment::Config c;
  NodeThread robot, virt;
  zmq::context_t ctx{1};
  EventLog device_log{"device"};
  TamperedDevice device;
  Server server;
  std::atomic<bool> quit{false};
  std::thread serving;
  fs::path dir;
  EventLog log{"learner"};
  TamperedSet(const std::string& name, TamperedDevice::Tamper t, std::vector<std::string> extra = {})
      : c(config([&] {
          std::vector<std::string> o = {"run.env=\"virtual\"", "run.seed=4", "net.reply_timeout_s=1",
                                        "net.resume_timeout_s=10"};
          o.insert(o.end(), extra.begin(), extra.end());
          return o;
        }())),
        robot(pb::ROBOT, c.net),
        virt(pb::VIRTUAL, c.net),
        device(device_log, std::move(t)),
        server(ctx, "127.0.0.1", 0, ServerSecurity{}, 65536),
        dir(made_dir(name)) {
    device_log.set_echo(false);
    serving = std::thread([this] {
      ServeOptions o;
      o.quit = &quit;
      o.poll_s = 0.01;
      serve(server, device, device_log, o);
    });
    log.set_echo(false);
    log.open((dir / "events.log").string());
  }
  ~TamperedSet() {
    quit = true;
    serving.join();
    fs::remove_all(dir);
  }
  RemoteOptions options() {
    RemoteOptions o;
    o.endpoints = {robot.endpoint(), server.endpoint(), virt.endpoint(), {}};
    o.log = &log;
    return o;
  }
  std::string events() const { return slurp(dir / "events.log"); }
};

std::uint64_t rejected_readings(const RemoteEnv& env) {
  for (const auto& l : env.link_stats()) {
    if (l.role == "device") return l.rejected_readings;
  }
  return 0;
}

TEST(RemoteEnvChecks, ADeviceReadingOutOfOrderOrFromTheFutureIsRejectedAndLogged) {
  TamperedSet set("order", [](std::int64_t period, pb::Envelope& e) {
    auto* r = e.mutable_device_reading();
    if (period == 2) r->set_t_capture_s(r->t_capture_s() + 0.5);     // captured after the period's end
    if (period == 3) r->set_reading_seq(1);                          // backwards
    if (period == 4) {
      for (int i = 0; i < r->stream_seq_size(); ++i) r->set_stream_seq(i, r->stream_seq(0));  // stuck
    }
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  env.reset(rng);
  ASSERT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  // period 4's stream: the first entry is the one repeated, the other 19 repeat its seq
  EXPECT_EQ(rejected_readings(env), 1u + 1u + 19u);
  const auto text = set.events();
  EXPECT_THAT(text, HasSubstr("rejected a device reading (1 so far): device reading"));
  EXPECT_THAT(text, HasSubstr("after the period's end"));
  EXPECT_THAT(text, HasSubstr("went backwards"));
  EXPECT_THAT(text, HasSubstr("stream_*: device reading_seq"));
  EXPECT_THAT(text, HasSubstr("repeated with another capture time"));
}

TEST(RemoteEnvChecks, AFutureSourceStampIsRejectedNotTakenAsANegativeAge) {
  TamperedSet set("stamp", [](std::int64_t period, pb::Envelope& e) {
    if (period == 2) e.mutable_device_reading()->set_source_stamp_s(monotonic_s() + 5.0);
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  env.reset(rng);
  ASSERT_EQ(env.step(0.0, rng).status, envs::StepStatus::kRunning);
  EXPECT_EQ(rejected_readings(env), 1u);
  EXPECT_THAT(set.events(), HasSubstr("the device's reading of period 2 is stamped "));
  EXPECT_THAT(set.events(), HasSubstr("s in the future (source_stamp_s)"));
}

TEST(RemoteEnvChecks, ADeviceErrorVoidsThePeriodAndIsLogged) {
  TamperedSet set("error", [](std::int64_t period, pb::Envelope& e) {
    if (period == 2) e.mutable_device_reading()->set_error("encoder 2 lost");
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_EQ(env.fault(), "device: encoder 2 lost");
  EXPECT_THAT(set.events(), HasSubstr("fault: the device reports an error: encoder 2 lost"));
}

TEST(RemoteEnvChecks, AnEmptyStreamUnderTheFitIsNamedAsSuch) {
  TamperedSet set("stream", [](std::int64_t, pb::Envelope& e) {
    auto* r = e.mutable_device_reading();
    r->clear_stream_t_capture_s();
    r->clear_stream_seq();
    r->clear_stream_x_m();
    r->clear_stream_valid();
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  EXPECT_THAT([&] { env.reset(rng); },
              ::testing::ThrowsMessage<core::InputError>(
                  HasSubstr("sent no readings in DeviceReading.stream_* during the 0.1 s warm-up of trial ")));
  EXPECT_THAT([&] { env.reset(rng); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("; hardware.hand_accel = \"fit\" needs them")));
}

TEST(RemoteEnvChecks, AReplayedReplyIsDroppedAndNamed) {
  // the device answers period 2 with a reply numbered as an old one
  TamperedSet set("replay", [](std::int64_t period, pb::Envelope& e) {
    if (period == 2) e.set_seq(1);
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), HasSubstr("sent no acceptable reply within 1 s (1 rejected: 1 replayed"));
  EXPECT_THAT(env.fault(), Not(HasSubstr("went silent")));
  std::uint64_t rejected = 0;
  for (const auto& l : env.link_stats()) {
    if (l.role == "device") rejected = l.rejected_replies;
  }
  EXPECT_EQ(rejected, 1u);
}

// ---------------------------------------------------------------------------------------
// item: realtime recovers from a stalled node as lockstep does

TEST(RemoteEnvChecks, RealtimeRecoversFromAStalledDevice) {
  // the device node stops for 2 s in the middle of a period (as under SIGSTOP): its queue fills,
  // and the learner's Hello of the next trial is answered only when it wakes, a round trip of
  // about a second from which no clock offset may be taken
  std::atomic<bool> stalled{false};
  TamperedSet set(
      "stall",
      [&](std::int64_t period, pb::Envelope&) {
        if (period == 3 && !stalled.exchange(true)) std::this_thread::sleep_for(std::chrono::seconds(2));
      },
      {"net.clock=\"realtime\"", "net.reply_timeout_s=1", "net.resume_timeout_s=10", "net.max_overruns=1000",
       "net.max_data_age_s=0.25"});
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), HasSubstr("the device node at tcp://127.0.0.1:"));
  env.reset(rng);
  ASSERT_FALSE(env.gave_up()) << env.fault();
  // the trial after the stall runs: its set points are not judged stale
  for (int i = 0; i < 3; ++i) {
    const auto r = env.step(0.0, rng);
    ASSERT_NE(r.status, envs::StepStatus::kFault) << env.fault();
    if (r.status == envs::StepStatus::kFailed) break;
  }
  env.stop_all("test done");
}

// ---------------------------------------------------------------------------------------
// issue 21 (7): the learner refuses stale data before any set point; the robot is the second line

TEST(RemoteEnvChecks, AReadingSecondsOldVoidsTheTrialBeforeAnySetPointIsSent) {
  for (const std::string clock : {"lockstep", "realtime"}) {
    SCOPED_TRACE(clock);
    TamperedSet set(
        "old_" + clock,
        [](std::int64_t, pb::Envelope& e) {
          auto* r = e.mutable_device_reading();
          r->set_source_stamp_s(r->source_stamp_s() - 5.0);  // a device whose stamps are 5 s old
        },
        {"net.clock=\"" + clock + "\"", "net.max_overruns=1000"});
    set.robot.log().open((set.dir / "robot.log").string());
    RemoteEnv env(set.c, set.options());
    core::Rng rng(1);
    env.reset(rng);
    const auto r = env.step(0.0, rng);
    EXPECT_EQ(r.status, envs::StepStatus::kFault);
    // 5 s less the request's own delay, give or take the clock offset's error
    EXPECT_THAT(env.fault(), ::testing::ContainsRegex("^device: reading is (4\\.9[0-9]|5\\.0[0-9]) s old"));
    EXPECT_THAT(env.fault(), HasSubstr(" s old when asked for (source_stamp_s; limit 0.1 s, net.max_data_age_s)"));
    EXPECT_THAT(set.events(), ::testing::ContainsRegex("fault: device: reading is (4\\.9[0-9]|5\\.0[0-9]) s old"));
    env.stop_all("test done");
    // the learner refused first: the robot never saw a set point computed from the stale data
    EXPECT_THAT(slurp(set.dir / "robot.log"), Not(HasSubstr("stale data")));
  }
}

TEST(RemoteEnvChecks, RealtimeSendsNoSetPointFromDataThatAgedPastTheLimit) {
  // fresh enough when fetched (97 ms), too old (over 100 ms) by the next set point
  TamperedSet set(
      "aged",
      [](std::int64_t, pb::Envelope& e) {
        auto* r = e.mutable_device_reading();
        r->set_source_stamp_s(r->source_stamp_s() - 0.097);
      },
      {"net.clock=\"realtime\"", "net.max_overruns=1000"});
  set.robot.log().open((set.dir / "robot.log").string());
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  env.reset(rng);
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), ::testing::ContainsRegex("^device: reading is 0\\.[1-9][0-9] s old"));
  EXPECT_THAT(env.fault(),
              HasSubstr(" s old at the set point of period 1 (limit 0.1 s, net.max_data_age_s); no set point sent"));
  EXPECT_THAT(set.events(), ::testing::ContainsRegex("safety: device: reading is 0\\.[1-9][0-9] s old"));
  env.stop_all("test done");
  EXPECT_THAT(slurp(set.dir / "robot.log"), Not(HasSubstr("stale data")));
}

// ---------------------------------------------------------------------------------------
// issue 21 (9): the warm-up says why no reading was taken; a device that stops later voids trials

TEST(RemoteEnvChecks, TheWarmUpErrorGivesTheReasonTheReadingsWereRefused) {
  TamperedSet set("refused", [](std::int64_t, pb::Envelope& e) {
    auto* r = e.mutable_device_reading();
    r->set_source_stamp_s(r->source_stamp_s() + 5.0);  // every reading from the future
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  try {
    env.reset(rng);
    ADD_FAILURE() << "the warm-up passed";
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, HasSubstr("virtual environment: the device at tcp://127.0.0.1:"));
    EXPECT_THAT(what, HasSubstr(" sent 100 readings in DeviceReading.stream_* during the 0.1 s warm-up of trial 1, "
                                "and none could be taken; the last was refused: the device's reading of period 0 "
                                "is stamped "));
    EXPECT_THAT(what, HasSubstr(" s in the future (source_stamp_s); hardware.hand_accel = \"fit\" needs them"));
    EXPECT_THAT(what, Not(HasSubstr("sent no readings")));
  }
}

TEST(RemoteEnvChecks, ADeviceThatStopsSendingItsStreamLaterVoidsTheTrialNamingIt) {
  // from trial 3 on the device answers without stream_* (each trial's warm-up starts at period -4)
  int trial = 0;
  TamperedSet set("silent", [&](std::int64_t period, pb::Envelope& e) {
    if (period == -4) ++trial;
    if (trial < 3) return;
    auto* r = e.mutable_device_reading();
    r->clear_stream_t_capture_s();
    r->clear_stream_seq();
    r->clear_stream_x_m();
    r->clear_stream_valid();
  });
  RemoteEnv env(set.c, set.options());
  core::Rng rng(1);
  for (int t = 1; t <= 2; ++t) {
    env.reset(rng);
    ASSERT_NE(env.step(0.0, rng).status, envs::StepStatus::kFault) << env.fault();
  }
  // not a usage error once the run is under way: the trial is void, with the device named
  ASSERT_NO_THROW(env.reset(rng));
  EXPECT_EQ(env.step(0.0, rng).status, envs::StepStatus::kFault);
  EXPECT_THAT(env.fault(), HasSubstr("virtual environment: the device at tcp://127.0.0.1:"));
  EXPECT_THAT(env.fault(), HasSubstr(" sent no readings in DeviceReading.stream_* during the 0.1 s warm-up of "
                                     "trial 3; hardware.hand_accel = \"fit\" needs them"));
  EXPECT_THAT(set.events(), HasSubstr("fault: virtual environment: the device at"));
  EXPECT_FALSE(env.gave_up());
}

TEST(RemoteEnvChecks, AHardwareFaultInEveryTrialAbortsTheRunWithItsFilesWhole) {
  // the device stops sending stream_* after its first trial: a hardware fault, not a usage error
  int trial = 0;
  TamperedSet set("abort", [&](std::int64_t period, pb::Envelope& e) {
    if (period == -4) ++trial;
    if (trial < 2) return;
    auto* r = e.mutable_device_reading();
    r->clear_stream_t_capture_s();
    r->clear_stream_seq();
    r->clear_stream_x_m();
    r->clear_stream_valid();
  }, {"run.max_trials=30"});
  RemoteEnv env(set.c, set.options());
  experiment::RunOptions opt;
  opt.out_dir = (set.dir / "run").string();
  const auto out_lock = experiment::claim_run_dir(opt.out_dir, false);
  const auto s = experiment::run_learning(set.c, env, opt);
  EXPECT_THAT(s.aborted, HasSubstr("10 trials in a row were void: virtual environment: the device at"));
  EXPECT_THAT(s.aborted, HasSubstr("sent no readings in DeviceReading.stream_*"));
  EXPECT_TRUE(fs::exists(set.dir / "run" / "summary.json"));
  EXPECT_THAT(slurp(set.dir / "run" / "summary.json"), HasSubstr("sent no readings in DeviceReading.stream_*"));
}

// ---------------------------------------------------------------------------------------
// issue 21: the run's end stops every node, once, through the supervisor's ends (shutdown at a
// normal end, estop with the reason otherwise), before the environment is destroyed

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

TEST(RemoteEnvChecks, TheRunsEndStopsEveryNodeOnceBeforeTheEnvironmentIsDestroyed) {
  {
    // a normal end: the nodes are told "the learner finished" by run_learning's shutdown()
    TamperedSet set("end_normal", [](std::int64_t, pb::Envelope&) {}, {"run.max_trials=2"});
    set.robot.log().open((set.dir / "robot.log").string());
    RemoteEnv env(set.c, set.options());
    EXPECT_FALSE(env.needs_watchdog());  // its links time out on their own
    experiment::RunOptions opt;
    opt.out_dir = (set.dir / "run").string();
    const auto out_lock = experiment::claim_run_dir(opt.out_dir, false);
    const auto s = experiment::run_learning(set.c, env, opt);
    ASSERT_TRUE(s.aborted.empty()) << s.aborted;
    // the environment is still alive: the stop came from the run's end, not from a destructor
    EXPECT_EQ(count_of(slurp(set.dir / "robot.log"), "stop requested: the learner finished"), 1u)
        << slurp(set.dir / "robot.log");
    env.stop_all("again");  // a node is told once
    EXPECT_EQ(count_of(slurp(set.dir / "robot.log"), "stop requested:"), 1u);
  }
  {
    // an aborted run: the nodes are e-stopped with the run's reason
    int trial = 0;
    TamperedSet set("end_abort", [&](std::int64_t period, pb::Envelope& e) {
      if (period == -4) ++trial;
      if (trial < 2) return;
      e.mutable_device_reading()->set_error("the test's device fault");
    }, {"run.max_trials=30"});
    set.robot.log().open((set.dir / "robot.log").string());
    std::string robot_log;
    {
      RemoteEnv env(set.c, set.options());
      experiment::RunOptions opt;
      opt.out_dir = (set.dir / "run").string();
      const auto out_lock = experiment::claim_run_dir(opt.out_dir, false);
      const auto s = experiment::run_learning(set.c, env, opt);
      ASSERT_THAT(s.aborted, HasSubstr("10 trials in a row were void"));
      robot_log = slurp(set.dir / "robot.log");
    }
    EXPECT_EQ(count_of(robot_log, "stop requested: 10 trials in a row were void: "), 1u) << robot_log;
    EXPECT_THAT(robot_log, Not(HasSubstr("stop requested: the learner finished")));
    // and the destructor told nobody again
    EXPECT_EQ(count_of(slurp(set.dir / "robot.log"), "stop requested:"), count_of(robot_log, "stop requested:"));
  }
}

// ---------------------------------------------------------------------------------------
// issue 21 (10): a device on its own clock, following docs/protocol.md section 10 literally

// A device that knows nothing of the learner's clock: it samples at 1 kHz on its own steady
// clock (1000 s off the learner's, to show that only differences matter) and maps it to trial time
// by the protocol's rule; the hand position it reads is the newest truth the learner forwarded.
class OwnClockDevice final : public NodeLogic {
 public:
  enum class Rule {
    kTrialStart,    // the old text: trial time = device time - device time at TrialStart
    kFirstRequest,  // docs/protocol.md now: anchored on the trial's first DeviceInput
  };
  explicit OwnClockDevice(Rule rule) : rule_(rule) {}
  pb::Role role() const override { return pb::DEVICE; }
  std::string open(const pb::Hello& h) override {
    dt_ = config_from_toml(h.config_toml(), "the learner's config").timing.control_dt_s;
    stopped_ = false;
    return {};
  }
  void stop(std::string_view) override { stopped_ = true; }
  std::string_view state() const override { return stopped_ ? "stopped" : "active"; }
  void handle(const pb::Envelope& req, double, pb::Envelope& reply) override {
    const double now = own_clock_s();
    if (req.has_trial_start()) {
      at_trial_start_ = now;
      anchored_ = false;
      seq_ = 0;
      reply.mutable_ack()->set_state("active");
      return;
    }
    const auto& in = req.device_input();
    if (!anchored_) {
      // the rule: the first DeviceInput after TrialStart arrives at or after trial time
      // t_s - control_dt_s (the start of its period); the old text took TrialStart as trial time 0
      origin_ = rule_ == Rule::kFirstRequest ? now : at_trial_start_;
      origin_trial_s_ = rule_ == Rule::kFirstRequest ? in.t_s() - dt_ : 0.0;
      next_capture_ = now;
      anchored_ = true;
    }
    if (in.truth_x_m_size() > 0) x_m_ = in.truth_x_m(in.truth_x_m_size() - 1);
    auto* out = reply.mutable_device_reading();
    out->Clear();
    out->set_period(in.period());
    out->set_valid(false);
    double captured = 0.0;
    // every reading captured since the last request and by t_s, oldest first, each once
    for (; next_capture_ <= now && origin_trial_s_ + (next_capture_ - origin_) <= in.t_s(); next_capture_ += 0.001) {
      captured = next_capture_;
      const double t = origin_trial_s_ + (captured - origin_);
      out->add_stream_t_capture_s(t);
      out->add_stream_seq(++seq_);
      out->add_stream_x_m(x_m_);
      out->add_stream_valid(true);
      out->set_t_capture_s(t);
      out->set_reading_seq(seq_);
      out->set_x_m(x_m_);
      out->set_y_m(0.0);
      out->set_z_m(0.0);
      out->set_valid(true);
    }
    if (!out->valid()) {
      out->set_x_m(std::nan(""));
      out->set_y_m(std::nan(""));
      out->set_z_m(std::nan(""));
    }
    // the stamp of the newest capture, on the node's monotonic clock (the one its envelopes carry)
    out->set_source_stamp_s(out->valid() ? captured - kOffset_s : monotonic_s());
  }

 private:
  static constexpr double kOffset_s = 1000.0;
  static double own_clock_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count() + kOffset_s;
  }
  Rule rule_;
  double dt_ = 0.02;
  bool stopped_ = false;
  bool anchored_ = false;
  double at_trial_start_ = 0.0, origin_ = 0.0, origin_trial_s_ = 0.0, next_capture_ = 0.0, x_m_ = 0.0;
  std::uint64_t seq_ = 0;
};

// the virtual stage in realtime with the own-clock device
struct OwnClockSet {
  experiment::Config c;
  NodeThread robot, virt;
  zmq::context_t ctx{1};
  EventLog device_log{"device"};
  OwnClockDevice device;
  Server server;
  std::atomic<bool> quit{false};
  std::thread serving;
  fs::path dir;
  EventLog log{"learner"};
  OwnClockSet(const std::string& name, OwnClockDevice::Rule rule)
      : c(config({"run.env=\"virtual\"", "run.seed=4", "net.clock=\"realtime\"", "net.max_overruns=1000"})),
        robot(pb::ROBOT, c.net),
        virt(pb::VIRTUAL, c.net),
        device(rule),
        server(ctx, "127.0.0.1", 0, ServerSecurity{}, 65536),
        dir(made_dir(name)) {
    device_log.set_echo(false);
    serving = std::thread([this] {
      ServeOptions o;
      o.quit = &quit;
      o.poll_s = 0.01;
      serve(server, device, device_log, o);
    });
    log.set_echo(false);
    log.open((dir / "events.log").string());
  }
  ~OwnClockSet() {
    quit = true;
    serving.join();
    fs::remove_all(dir);
  }
  RemoteOptions options() {
    RemoteOptions o;
    o.endpoints = {robot.endpoint(), server.endpoint(), virt.endpoint(), {}};
    o.log = &log;
    return o;
  }
};

TEST(RemoteEnvChecks, ADeviceOnItsOwnClockFollowingTheProtocolsRuleRuns) {
  {
    // the rule of docs/protocol.md section 10: every reading is taken, every decision runs
    OwnClockSet set("ownclock", OwnClockDevice::Rule::kFirstRequest);
    RemoteEnv env(set.c, set.options());
    core::Rng rng(1);
    env.reset(rng);
    for (int i = 0; i < 5; ++i) {
      const auto r = env.step(0.0, rng);
      ASSERT_NE(r.status, envs::StepStatus::kFault) << env.fault();
      if (r.status == envs::StepStatus::kFailed) break;
    }
    env.stop_all("test done");
    EXPECT_EQ(rejected_readings(env), 0u) << slurp(set.dir / "events.log");
  }
  {
    // the old text (trial time from TrialStart) runs ahead by the warm-up and a period: no reading
    // is ever captured by a period's end, and the warm-up fails
    OwnClockSet set("oldclock", OwnClockDevice::Rule::kTrialStart);
    RemoteEnv env(set.c, set.options());
    core::Rng rng(1);
    EXPECT_THAT([&] { env.reset(rng); },
                ::testing::ThrowsMessage<core::InputError>(HasSubstr("during the 0.1 s warm-up of trial 1")));
    env.stop_all("test done");
  }
}

// ---------------------------------------------------------------------------------------
// item: refused CURVE keys go to the event log, throttled

TEST(Transport, RefusedKeysGoToTheEventLogThrottled) {
  const auto dir = made_dir("curve");
  for (const char* name : {"server", "client", "stranger"}) write_keypair(generate_keypair(), dir.string(), name);
  std::uint64_t refused = 0;
  {
    experiment::NetParams n;
    NodeThread robot(pb::ROBOT, n, ServerSecurity{(dir / "server.key").string(), (dir / "client.pub").string(), {}});
    robot.log().open((dir / "robot.log").string());
    const auto stranger = read_key_file((dir / "stranger.key").string(), true);
    const auto server = read_key_file((dir / "server.pub").string(), false);
    zmq::context_t ctx;
    // strangers knocking over and over, as a flood of handshakes would: new sockets, and each
    // trying again every few milliseconds
    std::deque<zmq::socket_t> socks;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (robot.refused_clients() < 500 && std::chrono::steady_clock::now() < end) {
      if (socks.size() >= 20) socks.pop_front();
      socks.emplace_back(ctx, zmq::socket_type::dealer);
      auto& s = socks.back();
      s.set(zmq::sockopt::linger, 0);
      s.set(zmq::sockopt::reconnect_ivl, 2);
      s.set(zmq::sockopt::reconnect_ivl_max, 2);
      s.set(zmq::sockopt::curve_serverkey, server.public_key);
      s.set(zmq::sockopt::curve_publickey, stranger.public_key);
      s.set(zmq::sockopt::curve_secretkey, stranger.secret_key);
      s.connect(robot.endpoint());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    for (auto& s : socks) s.close();
    robot.quit();
    refused = robot.refused_clients();
  }
  ASSERT_GE(refused, 500u);
  const auto text = slurp(dir / "robot.log");
  std::istringstream lines(text);
  int logged = 0, one_by_one = 0;
  std::uint64_t counted = 0;
  const std::regex since(R"(\((\d+) refused since the last line)"), more(R"((\d+) more client key\(s\) refused)");
  for (std::string line; std::getline(lines, line);) {
    if (line.find("security: ") == std::string::npos) continue;
    ++logged;
    std::smatch m;
    if (std::regex_search(line, m, since) || std::regex_search(line, m, more)) {
      counted += std::stoull(m[1]);
    } else if (line.find("refused client key") != std::string::npos) {
      ++one_by_one;
    }
  }
  EXPECT_EQ(one_by_one, 10);
  EXPECT_LE(logged, 20);
  // every refusal is either logged or counted in a later line
  EXPECT_EQ(one_by_one + counted, refused);
  EXPECT_THAT(text, HasSubstr("in all)"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vrl::net
