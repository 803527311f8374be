#include "vrl/experiment/learn.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <vector>
#include <nlohmann/json.hpp>

#include "vrl/core/check.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/envs/io_record.h"
#include "vrl/learning/model_file.h"
#include "vrl/test_util/files.h"
#include "vrl/test_util/forwarding_arm.h"
#include "crash_at.h"

namespace vrl::experiment {
namespace {

using vrl::test_util::slurp;
using vrl::test_util::fresh_dir;

namespace fs = std::filesystem;
using ::testing::HasSubstr;



Config small(int trials) {
  Config c;
  c.run.max_trials = trials;
  c.run.trace_seconds = 5.0;
  return c;
}

RunSummary run(const Config& c, const fs::path& dir, const std::string& init = "",
               RunObserver* observer = nullptr) {
  auto env = make_env(c);
  RunOptions o;
  o.out_dir = dir.string();
  o.init_model = init;
  o.observer = observer;
  return run_learning(c, *env, o);
}


std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t at = 0;
  for (std::size_t nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1) out.push_back(text.substr(at, nl - at));
  if (at < text.size()) out.push_back(text.substr(at) + " (no newline)");
  return out;
}

TEST(Learn, WritesEveryFile) {
  const auto dir = fresh_dir("files");
  const auto s = run(small(40), dir);
  EXPECT_EQ(s.trials, 40);
  for (const char* f : {"config.toml", "trials.csv", "model.vrlm", "summary.json", "trace.csv"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const auto summary = nlohmann::json::parse(slurp(dir / "summary.json"));
  for (const char* k : {"reached", "trials", "first_success", "units_critic", "units_actor", "steps",
                        "wall_s", "seed"}) {
    EXPECT_TRUE(summary.contains(k)) << k;
  }
  EXPECT_EQ(summary["trials"], 40);
  // one header and one row per trial
  const auto csv = slurp(dir / "trials.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 41);
  EXPECT_THAT(csv, HasSubstr("trial,steps,hold_s,units_critic,units_actor,success,end\n1,"));
  // the resolved config reproduces the run
  const auto again = load_config((dir / "config.toml").string(), {});
  EXPECT_EQ(to_toml(again), to_toml(small(40)));
  fs::remove_all(dir);
}

TEST(Learn, SameSeedSameFilesBitForBit) {
  const auto a = fresh_dir("det_a"), b = fresh_dir("det_b"), c = fresh_dir("det_c");
  auto cfg = small(150);
  run(cfg, a);
  run(cfg, b);
  for (const char* f : {"config.toml", "trials.csv", "model.vrlm", "trace.csv"}) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  auto sa = nlohmann::json::parse(slurp(a / "summary.json"));
  auto sb = nlohmann::json::parse(slurp(b / "summary.json"));
  // a measurement of the machine and a time stamp, not of the run: two runs straddling a
  // second boundary differ in utc_date
  for (auto* s : {&sa, &sb}) {
    s->erase("wall_s");
    (*s)["provenance"].erase("utc_date");
  }
  EXPECT_EQ(sa, sb);
  cfg.run.seed = 2;
  run(cfg, c);
  EXPECT_NE(slurp(a / "trials.csv"), slurp(c / "trials.csv"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Learn, ArmEnvironmentsAreDeterministicToo) {
  for (const char* env : {"virtual", "real"}) {
    const auto a = fresh_dir(std::string("det_") + env + "_a"), b = fresh_dir(std::string("det_") + env + "_b");
    auto cfg = small(12);
    from_string(env, cfg.run.env);
    run(cfg, a);
    run(cfg, b);
    for (const char* f : {"trials.csv", "model.vrlm", "trace.csv"}) {
      EXPECT_EQ(slurp(a / f), slurp(b / f)) << env << " " << f;
    }
    for (const auto& d : {a, b}) fs::remove_all(d);
  }
}

// the example of docs/hardware.md section 3: one's own arm through the composition and
// run_learning writes the run make_env's environment writes
TEST(Learn, OwnArmThroughTheCompositionWritesTheEmbeddedRun) {
  const auto a = fresh_dir("own_arm"), b = fresh_dir("own_arm_embedded");
  Config c = small(8);
  c.run.env = EnvKind::kVirtual;
  envs::VirtualStandIns sim(c.task, c.timing, c.hardware);
  test_util::ForwardingArm arm(sim.arm);  // a lab's own arm class, here forwarding to the stand-in
  envs::VirtualComposition env(c.task, c.timing, c.hardware, static_cast<std::uint64_t>(c.run.seed), arm,
                               sim.device, sim.plant);
  RunOptions o;
  o.out_dir = a.string();
  run_learning(c, env, o);
  run(c, b);
  for (const char* f : {"config.toml", "trials.csv", "model.vrlm", "trace.csv"}) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  }
  for (const auto& d : {a, b}) fs::remove_all(d);
}

TEST(Learn, ContinuesFromAModelAndRecordsWhereItCameFrom) {
  const auto a = fresh_dir("init_a"), b = fresh_dir("init_b");
  const auto first = run(small(60), a);
  const auto second = run(small(5), b, (a / "model.vrlm").string());
  EXPECT_GE(second.units_critic, first.units_critic);
  const auto summary = nlohmann::json::parse(slurp(b / "summary.json"));
  EXPECT_EQ(summary["init_model"]["path"], (a / "model.vrlm").string());
  EXPECT_EQ(summary["init_model"]["units"], first.units_critic);
  EXPECT_EQ(summary["init_model"]["provenance"]["env"], "sim");
  const auto model = learning::load_model((b / "model.vrlm").string());
  EXPECT_EQ(model.header["provenance"]["init_model"]["path"], (a / "model.vrlm").string());
  for (const auto& d : {a, b}) fs::remove_all(d);
}

// a run from --init stopped before any trial ended reports the units of the model it saved (the
// initial one), not 0 (issue 22 item 19)
TEST(Learn, AnEarlyStopReportsTheSavedModelsUnits) {
  const auto a = fresh_dir("early_a"), b = fresh_dir("early_b");
  const auto first = run(small(60), a);
  ASSERT_GT(first.units_critic, 0);
  std::atomic<bool> stop{true}, now{true};
  auto c = small(5);
  auto env = make_env(c);
  RunOptions o;
  o.out_dir = b.string();
  o.init_model = (a / "model.vrlm").string();
  o.stop = &stop;
  o.stop_now = &now;
  const auto s = run_learning(c, *env, o);
  EXPECT_EQ(s.trials, 0);
  EXPECT_EQ(s.units_critic, first.units_critic);
  const auto summary = nlohmann::json::parse(slurp(b / "summary.json"));
  EXPECT_EQ(summary["units_critic"], first.units_critic);
  EXPECT_EQ(learning::load_model((b / "model.vrlm").string()).model.size(), first.units_critic);
  for (const auto& d : {a, b}) fs::remove_all(d);
}

// a world whose every step is `script`'s of the step count in the trial (1, 2, ...): the tests
// of what the learner may be shown
class ScriptedEnv final : public envs::Env {
 public:
  ScriptedEnv(std::string name, std::function<envs::StepResult(int)> script, envs::Observation start = {})
      : name_(std::move(name)), script_(std::move(script)), start_(start) {}
  std::string_view name() const override { return name_; }
  envs::Observation reset(core::Rng&) override {
    steps_ = 0;
    return start_;
  }
  envs::StepResult step(double, core::Rng&) override {
    envs::StepResult r = script_(++steps_);
    r.control_steps = 1;
    return r;
  }
  int control_steps_per_decision() const override { return 1; }
  double control_dt_s() const override { return 0.02; }
  std::string_view fault() const override { return {}; }

 private:
  std::string name_;
  std::function<envs::StepResult(int)> script_;
  envs::Observation start_;
  int steps_ = 0;
};

// `trials` trials of the default learner on `env` in a fresh folder: the summary and trials.csv's
// lines
std::pair<RunSummary, std::vector<std::string>> scripted_run(const std::string& name, int trials, envs::Env& env) {
  const auto dir = fresh_dir(name);
  RunOptions o;
  o.out_dir = dir.string();
  const auto s = run_learning(small(trials), env, o);
  auto rows = lines(slurp(dir / "trials.csv"));
  fs::remove_all(dir);
  return {s, rows};
}

// a world (a peer, a plugin, a record) that reports values no pendulum has: every trial is void,
// the learner never sees them (no invariant fails), and the run ends naming the value (issue 22
// items 6 and 9)
TEST(Learn, AnImplausibleObservationVoidsTheTrialAndNeverReachesTheLearner) {
  ScriptedEnv env("absurd", [](int step) {
    envs::StepResult r;
    r.obs.theta_dot_rad_s = step >= 3 ? 1e300 : 0.01;
    return r;
  });
  const auto dir = fresh_dir("absurd");
  RunOptions o;
  o.out_dir = dir.string();
  const auto s = run_learning(small(30), env, o);
  EXPECT_EQ(s.trials, 10);
  EXPECT_EQ(s.faults, 10);
  EXPECT_THAT(s.aborted, HasSubstr("10 trials in a row were void: the absurd environment gave an implausible "
                                   "observation, theta_dot = 1e+300 rad/s (plausible: within ±1000 rad/s) after 3 "
                                   "control steps"));
  const auto rows = lines(slurp(dir / "trials.csv"));
  ASSERT_EQ(rows.size(), 11u);
  EXPECT_EQ(rows[1], "1,3,0.06,0,0,0,fault");
  fs::remove_all(dir);
}

// a hand reading past twice the workspace is a broken device, not a failure of the learner's
// (issue 22 item 9: readings of 1e300 m, or of 5 m, counted as ordinary failures)
TEST(Learn, AHandPastTheWorkspaceVoidsTheTrial) {
  ScriptedEnv env("far", [](int step) {
    envs::StepResult r;
    r.obs.theta_rad = 0.01 * step;
    r.obs.x_m = step >= 2 ? 5.0 : 0.0;
    r.status = step >= 2 ? envs::StepStatus::kFailed : envs::StepStatus::kRunning;
    return r;
  });
  const auto [s, rows] = scripted_run("farhand", 2, env);
  EXPECT_EQ(s.faults, 2);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_THAT(rows[1], testing::MatchesRegex("1,2,0\\.04,[0-9]+,[0-9]+,0,fault"));
}

// a plausible but frozen angle (a virtual node that repeats theta = 5e-324 while x moves) voids
// the trial after 2 s instead of counting as a 600 s success (issue 22 item 9)
TEST(Learn, AFrozenAngleVoidsTheTrial) {
  envs::Observation start;
  start.theta_rad = 5e-324;
  ScriptedEnv env(
      "frozen",
      [](int step) {
        envs::StepResult r;
        r.obs.theta_rad = 5e-324;
        r.obs.x_dot_m_s = 0.001 * (step % 7);
        return r;
      },
      start);
  const auto [s, rows] = scripted_run("frozen", 3, env);
  EXPECT_EQ(s.trials, 3);
  EXPECT_EQ(s.faults, 3);
  EXPECT_EQ(s.first_success, 0);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_THAT(rows[1], testing::MatchesRegex("1,100,2\\.00,[0-9]+,[0-9]+,0,fault"));
}

// an angle that moves, even by one bit a step, is not frozen
TEST(Learn, AnAngleThatMovesIsNotFrozen) {
  double theta = 0.01;
  ScriptedEnv env("creeping", [&theta](int step) {
    envs::StepResult r;
    theta = std::nextafter(theta, 1.0);
    r.obs.theta_rad = theta;
    if (step % 300 == 0) r.status = envs::StepStatus::kFailed;
    return r;
  });
  const auto [s, rows] = scripted_run("creeping", 2, env);
  EXPECT_EQ(s.trials, 2);
  EXPECT_EQ(s.faults, 0);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_THAT(rows[1], testing::MatchesRegex("1,300,6\\.00,[0-9]+,[0-9]+,0,failure"));
}

// a learner that parts from its record is bad input, not a fault of the world: the error
// reaches the caller (vrl replay's exit 2) instead of ending the run as aborted
TEST(Learn, ALearnerThatPartsFromItsRecordIsAnError) {
  const auto rec = fresh_dir("part_rec"), rep = fresh_dir("part_rep");
  auto c = small(3);
  auto env = make_env(c);
  RunOptions o;
  o.out_dir = rec.string();
  o.record_io = true;
  run_learning(c, *env, o);
  envs::ReplayEnv replay(rec / kIoRecordFile);
  auto other = c;
  other.learner.gamma = 0.5;  // another learner than the recorded one
  RunOptions r;
  r.out_dir = rep.string();
  r.stop = replay.stop();
  r.stop_now = replay.stop_now();
  EXPECT_THAT([&] { run_learning(other, replay, r); },
              testing::ThrowsMessage<envs::BadInput>(HasSubstr("the learner did not do what the recorded one did")));
  for (const auto& d : {rec, rep}) fs::remove_all(d);
}

// summary.json reads back into the summary that wrote it (vrl study --resume relies on it)
TEST(Learn, SummaryRoundTripsThroughItsJson) {
  RunSummary s;
  s.reached = true;
  s.trials = 1122;
  s.first_success = 1100;
  s.units_critic = s.units_actor = 259;
  s.steps = 528452;
  s.best_hold_s = 600.0;
  s.faults = 2;
  s.aborted = "sensor";
  s.wall_s = 0.25;
  const Config c;
  const auto back = RunSummary::from_json(s.to_json(c, nullptr));
  EXPECT_EQ(back.to_json(c, nullptr), s.to_json(c, nullptr));
  RunSummary none;
  EXPECT_EQ(RunSummary::from_json(none.to_json(c, nullptr)).first_success, 0);
  EXPECT_THROW(RunSummary::from_json(nlohmann::json::object()), nlohmann::json::exception);
}

TEST(Learn, UnwritableOutputFolderIsAClearError) {
  if (geteuid() == 0) {
    // root writes anywhere; a path under a regular file cannot be created by anyone
    const auto file = fresh_dir("plainfile");
    std::ofstream(file) << "x";
    EXPECT_THAT([&] { run(small(1), file / "sub"); },
                ::testing::ThrowsMessage<core::InputError>(HasSubstr("cannot create it")));
    fs::remove(file);
  } else {
    EXPECT_THAT([&] { run(small(1), "/proc/vrl-out"); },
                ::testing::ThrowsMessage<core::InputError>(HasSubstr("output folder '/proc/vrl-out'")));
  }
}

TEST(Learn, TruncatedInitialModelIsAClearError) {
  const auto a = fresh_dir("trunc");
  run(small(30), a);
  const auto model = slurp(a / "model.vrlm");
  std::ofstream(a / "bad.vrlm", std::ios::binary) << model.substr(0, model.size() / 2);
  EXPECT_THAT([&] { run(small(1), a / "out", (a / "bad.vrlm").string()); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("truncated")));
  fs::remove_all(a);
}

TEST(Learn, TraceHoldsTheFirstSecondsOfTheLastTrial) {
  const auto dir = fresh_dir("trace");
  auto cfg = small(20);
  cfg.run.trace_seconds = 0.5;
  run(cfg, dir);
  const auto trace = slurp(dir / "trace.csv");
  EXPECT_THAT(trace, HasSubstr("t_s,x_command_m,x_measured_m,theta_deg\n0.02,"));
  EXPECT_LE(std::count(trace.begin(), trace.end(), '\n'), 1 + 25);
  fs::remove_all(dir);
}

// a second Ctrl-C ends the run in the middle of a trial: that trial is void, so the files are
// those of a run that ended before it, byte for byte
TEST(Learn, StopNowVoidsTheTrialInProgress) {
  struct StopInTrial final : RunObserver {
    std::atomic<bool> stop{false}, now{false};
    int pending_trial = 0;
    double pending_left = -1;
    void on_decision(int trial, const envs::Observation&, const learning::Decision&) override {
      if (trial == 3 && ++decisions == 1) stop = true;  // the first Ctrl-C, mid-trial
      if (trial == 3 && decisions == 2) now = true;      // the second
    }
    void on_trial(const TrialRecord&, const RunSummary&) override {}
    void on_stop_pending(int trial, double left) override {
      pending_trial = trial;
      pending_left = left;
    }
    int decisions = 0;
  } obs;
  const auto whole = fresh_dir("stop_whole");
  const auto cut = fresh_dir("stop_cut");
  run(small(2), whole);
  auto c = small(10);
  auto env = make_env(c);
  RunOptions o;
  o.out_dir = cut.string();
  o.observer = &obs;
  o.stop = &obs.stop;
  o.stop_now = &obs.now;
  const auto s = run_learning(c, *env, o);
  EXPECT_TRUE(s.interrupted);
  EXPECT_EQ(s.trials, 2);
  EXPECT_EQ(obs.pending_trial, 3);
  EXPECT_GT(obs.pending_left, 0.0);  // time to the trial's end at this pace
  for (const char* f : {"trials.csv", "model.vrlm", "trace.csv"}) EXPECT_EQ(slurp(cut / f), slurp(whole / f)) << f;
  fs::remove_all(whole);
  fs::remove_all(cut);
}

// a run that crashed in a folder where an earlier run had finished must not leave that run's
// summary beside its own config and trials (vrl study --resume then reused it); and the
// summary names its config's hash, so that the two prove they belong together
TEST(Learn, ANewRunRemovesTheEarlierSummaryFirst) {
  const auto dir = fresh_dir("stale");
  run(small(3), dir);
  const auto first = nlohmann::json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(first["config_hash"], config_hash(slurp(dir / "config.toml")));
  CrashAt crash(2);
  EXPECT_THROW(run(small(6), dir, "", &crash), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  EXPECT_EQ(lines(slurp(dir / "trials.csv")).size(), 3u);  // the header and the new run's 2 rows
  fs::remove_all(dir);
}

// every write is checked: a full disk ends the run naming the file (it used to finish, exit 0
// and write a summary of every trial over a trials.csv that had stopped growing)
TEST(Learn, AFullDiskEndsTheRunNamingTheFile) {
  const auto dir = fresh_dir("full");
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", dir / "trials.csv");
  EXPECT_THAT([&] { run(small(5), dir); },
              ::testing::ThrowsMessage<core::InputError>(
                  ::testing::AllOf(HasSubstr((dir / "trials.csv").string()), HasSubstr("No space left"))));
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}

TEST(Learn, AFullDiskLeavesNoHalfWrittenFile) {
  const auto dir = fresh_dir("full_atomic");
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", dir / "summary.json.tmp");
  EXPECT_THAT([&] { run(small(2), dir); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr((dir / "summary.json").string())));
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir / "summary.json.tmp")));
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}

// the stop-now path ends in the same checked writes: a full disk names the file and leaves
// neither a temporary nor a summary
TEST(Learn, StopNowOnAFullDiskLeavesNoHalfWrittenFile) {
  struct StopNow final : RunObserver {
    std::atomic<bool> stop{false};
    void on_decision(int trial, const envs::Observation&, const learning::Decision&) override {
      if (trial == 2) stop = true;
    }
    void on_trial(const TrialRecord&, const RunSummary&) override {}
  } obs;
  const auto dir = fresh_dir("stop_full");
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", dir / "trace.csv.tmp");
  auto c = small(10);
  auto env = make_env(c);
  RunOptions o;
  o.out_dir = dir.string();
  o.observer = &obs;
  o.stop = &obs.stop;
  o.stop_now = &obs.stop;  // the same flag: the first sign of a stop ends the trial at once
  EXPECT_THAT([&] { run_learning(c, *env, o); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr((dir / "trace.csv").string())));
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir / "trace.csv.tmp")));
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  EXPECT_EQ(lines(slurp(dir / "trials.csv")).size(), 2u);  // the header and trial 1; trial 2 is void
  fs::remove_all(dir);
}

// one run per folder: a second run would mix with the first's files (an old replay.csv, an
// old summary beside a new config); --force replaces a run, but never a user's other files
TEST(Learn, AnOutputFolderHoldsOneRun) {
  const auto dir = fresh_dir("claim");
  (void)claim_run_dir(dir.string(), false);  // absent: created
  EXPECT_TRUE(fs::is_directory(dir));
  (void)claim_run_dir(dir.string(), false);  // empty: used
  run(small(2), dir);
  std::ofstream(dir / "replay.csv") << "old";
  EXPECT_THAT([&] { (void)claim_run_dir(dir.string(), false); },
              ::testing::ThrowsMessage<core::InputError>(
                  ::testing::AllOf(HasSubstr("already holds files"), HasSubstr("--force"))));
  std::ofstream(dir / "notes.txt") << "mine";
  fs::create_directories(dir / "plots");
  EXPECT_THAT([&] { (void)claim_run_dir(dir.string(), true); },
              ::testing::ThrowsMessage<core::InputError>(
                  ::testing::AllOf(HasSubstr("notes.txt"), HasSubstr("plots"), HasSubstr("nothing was removed"))));
  EXPECT_TRUE(fs::exists(dir / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "replay.csv"));
  fs::remove(dir / "notes.txt");
  fs::remove(dir / "plots");
  (void)claim_run_dir(dir.string(), true);
  EXPECT_TRUE(fs::is_directory(dir));
  EXPECT_TRUE(fs::is_empty(dir));
  std::ofstream(dir / "x") << "x";
  EXPECT_THAT([&] { (void)claim_run_dir((dir / "x").string(), true); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("not a folder")));
  fs::remove_all(dir);
}

// a claim holds the folder until it is released: a second claim meanwhile, --force or not, is
// refused naming the holder, and touches nothing
TEST(Learn, AClaimedFolderIsHeldUntilReleased) {
  const auto dir = fresh_dir("held");
  {
    const auto lock = claim_run_dir(dir.string(), false);
    ASSERT_TRUE(lock.held());
    const auto pid = fmt::format("pid {}", ::getpid());
    for (const bool force : {false, true}) {
      EXPECT_THAT([&] { (void)claim_run_dir(dir.string(), force); },
                  ::testing::ThrowsMessage<core::InputError>(
                      ::testing::AllOf(HasSubstr("is in use by another vrl process"), HasSubstr(pid))));
    }
    EXPECT_THAT([&] { (void)hold_out_dir(dir); },
                ::testing::ThrowsMessage<core::InputError>(HasSubstr(pid)));
    EXPECT_TRUE(fs::exists(dir / core::kFolderLockFile));
  }
  EXPECT_TRUE(fs::is_empty(dir));  // released: the lock file is gone
  // one left by a crashed process holds nothing: the folder still counts as empty
  std::ofstream(dir / core::kFolderLockFile) << "999999\n";
  { const auto lock = claim_run_dir(dir.string(), false); }
  EXPECT_TRUE(is_run_file(core::kFolderLockFile, false));
  // vrl up --curve's keys are its own, a user's other key is not
  EXPECT_TRUE(is_run_file("keys", true));
  EXPECT_TRUE(is_run_file("keys/learner.key", false));
  EXPECT_FALSE(is_run_file("keys/mine.key", false));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vrl::experiment

namespace vrl::experiment {
namespace {

// The linear learner on the paper's protocol: random search over feedback gains meets the stop
// rule (6 successes of 10 minutes in a row) in the computer simulation well within its cap.
TEST(LinearLearner, MeetsTheStopRuleInTheSimulation) {
  for (const std::int64_t seed : {1, 2, 3}) {
    Config c = small(300);
    c.run.learner = learning::LearnerKind::kLinear;
    c.run.seed = seed;
    const auto dir = fresh_dir("linear-sim-" + std::to_string(seed));
    const auto s = run(c, dir);
    EXPECT_TRUE(s.reached) << "seed " << seed << ": " << s.trials << " trials";
    EXPECT_EQ(s.units_critic, 0);
    const auto m = learning::load_model((dir / "model.vrlm").string());
    EXPECT_EQ(m.kind, learning::LearnerKind::kLinear);
    EXPECT_TRUE(m.linear.settled);
    // its config names the learner, so the run repeats from it
    EXPECT_THAT(slurp(dir / "config.toml"), HasSubstr("learner = 'linear'"));
  }
}

TEST(LinearLearner, TransfersItsGainsAndRefusesAnotherLearnersModel) {
  Config c = small(300);
  c.run.learner = learning::LearnerKind::kLinear;
  const auto sim = fresh_dir("linear-transfer-sim");
  ASSERT_TRUE(run(c, sim).reached);
  // the sim's settled gains run unperturbed first on the virtual task
  Config v = c;
  v.run.env = EnvKind::kVirtual;
  v.run.max_trials = 2;
  const auto virt = fresh_dir("linear-transfer-virtual");
  run(v, virt, (sim / "model.vrlm").string());
  EXPECT_THAT(slurp(virt / "summary.json"), HasSubstr("\"learner\": \"linear\""));
  // an actor-critic run does not take it, nor the linear learner an actor-critic's model
  const auto ac = fresh_dir("linear-transfer-ac");
  EXPECT_THAT([&] { run(small(2), ac, (sim / "model.vrlm").string()); },
              ::testing::ThrowsMessage<core::InputError>(
                  HasSubstr("the initial model is a 'linear' learner's, but this run's learner is 'actor_critic'")));
  const auto ac_run = fresh_dir("linear-transfer-ac-model");
  run(small(2), ac_run);
  EXPECT_THAT([&] { run(c, fresh_dir("linear-transfer-x"), (ac_run / "model.vrlm").string()); },
              ::testing::ThrowsMessage<core::InputError>(
                  HasSubstr("the initial model is a 'actor_critic' learner's, but this run's learner is 'linear'")));
}

}  // namespace
}  // namespace vrl::experiment

namespace vrl::experiment {
namespace {

// eq. (1)'s exact state at rest is no frozen sensor: a pole started upright under a learner
// that does not move holds theta = 0 to the last bit, a success, not a void trial
TEST(FrozenTheta, TheSimulationsExactStateAtRestIsNoFault) {
  Config c = small(1);
  c.task.theta0_std_deg = 0.0;
  const auto s = run(c, fresh_dir("exact-rest"));
  EXPECT_EQ(s.faults, 0);
  EXPECT_EQ(s.first_success, 1);
}

}  // namespace
}  // namespace vrl::experiment

namespace vrl::experiment {
namespace {

// The model-based learner: a least-squares fit of the dynamics and its LQR feedback meet the
// stop rule in the computer simulation within a few tens of trials, and its fit carries over
TEST(LqrLearner, MeetsTheStopRuleInTheSimulationAndTransfers) {
  for (const std::int64_t seed : {1, 2, 3}) {
    Config c = small(60);
    c.run.learner = learning::LearnerKind::kLqr;
    c.run.seed = seed;
    const auto dir = fresh_dir("lqr-sim-" + std::to_string(seed));
    const auto s = run(c, dir);
    EXPECT_TRUE(s.reached) << "seed " << seed << ": " << s.trials << " trials";
    const auto m = learning::load_model((dir / "model.vrlm").string());
    EXPECT_EQ(m.kind, learning::LearnerKind::kLqr);
    EXPECT_TRUE(m.lqr.fitted && m.lqr.settled);
    EXPECT_GT(m.lqr.transitions, 20);
    if (seed == 1) {
      Config v = c;
      v.run.env = EnvKind::kVirtual;
      v.run.max_trials = 1;
      const auto virt = fresh_dir("lqr-transfer-virtual");
      run(v, virt, (dir / "model.vrlm").string());
      // the settled feedback runs as it is, and the virtual trial's transitions join the fit
      EXPECT_EQ(learning::load_model((virt / "model.vrlm").string()).lqr.transitions, m.lqr.transitions + 5999);
    }
  }
}

}  // namespace
}  // namespace vrl::experiment
