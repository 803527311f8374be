#include "vrl/envs/io_record.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/envs/sim_env.h"

namespace vrl::envs {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Samples final : ControlObserver {
  std::vector<ControlSample> got;
  void on_control_step(const ControlSample& s) override { got.push_back(s); }
};

// what a learner saw of one trial
struct Seen {
  std::vector<Observation> obs;
  std::vector<StepResult> steps;
  std::vector<ControlSample> samples;
};

bool same(const Observation& a, const Observation& b) {
  return a.theta_rad == b.theta_rad && a.theta_dot_rad_s == b.theta_dot_rad_s && a.x_m == b.x_m &&
         a.x_dot_m_s == b.x_dot_m_s;
}

// commands of a fixed pattern; trial 2 pushes the hand one way until the run fails
double command(int trial, int k) { return trial == 2 ? 0.02 : 0.004 * ((k % 3) - 1); }

// trials of a few decisions each, or until failure
std::vector<Seen> drive(Env& env, int trials, int decisions, core::Rng& rng) {
  std::vector<Seen> out;
  Samples samples;
  env.set_observer(&samples);
  for (int t = 1; t <= trials; ++t) {
    Seen s;
    samples.got.clear();
    s.obs.push_back(env.reset(rng));
    for (int k = 0; k < decisions; ++k) {
      s.steps.push_back(env.step(command(t, k), rng));
      if (s.steps.back().status != StepStatus::kRunning) break;
    }
    s.samples = samples.got;
    out.push_back(std::move(s));
  }
  env.set_observer(nullptr);
  return out;
}

class IoRecord : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("vrl_io_record_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = dir_ / "io.vrlrec";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // records three trials of the eq. (1) simulation; returns what the learner saw
  std::vector<Seen> record(bool void_last = false) {
    SimEnv sim({}, {});
    IoRecordHeader h{"sim", sim.control_dt_s(), sim.control_steps_per_decision(),
                     R"({"what":"a test"})", std::string("ATTACHED\0bytes", 14)};
    RecordingEnv rec(sim, path_, h);
    core::Rng rng(5);
    auto seen = drive(rec, 3, 40, rng);
    if (void_last) rec.void_trial();
    rec.close();
    return seen;
  }

  std::string bytes() const {
    std::ifstream f(path_, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }
  void write(const std::string& b) const {
    std::ofstream(path_, std::ios::binary | std::ios::trunc) << b;
  }

  std::string load_error() const {
    try {
      ReplayEnv r(path_);
    } catch (const core::InputError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path dir_, path_;
};

TEST_F(IoRecord, ReplaysEveryMeasurementAndControlPeriodBitForBit) {
  const auto recorded = record();
  ASSERT_EQ(recorded[1].steps.back().status, StepStatus::kFailed);  // the record holds a failure
  ReplayEnv replay(path_);
  EXPECT_EQ(replay.header().env_name, "sim");
  EXPECT_EQ(replay.header().meta, R"({"what":"a test"})");
  EXPECT_EQ(replay.header().control_steps_per_decision, 5);
  EXPECT_EQ(replay.trials(), 3);
  EXPECT_TRUE(replay.torn().empty());
  core::Rng other(99);  // a replay draws nothing: any generator gives the same stream
  const auto replayed = drive(replay, 3, 40, other);
  ASSERT_EQ(replayed.size(), recorded.size());
  for (std::size_t t = 0; t < recorded.size(); ++t) {
    ASSERT_EQ(replayed[t].steps.size(), recorded[t].steps.size()) << "trial " << t + 1;
    EXPECT_TRUE(same(replayed[t].obs[0], recorded[t].obs[0]));
    for (std::size_t k = 0; k < recorded[t].steps.size(); ++k) {
      EXPECT_EQ(replayed[t].steps[k].status, recorded[t].steps[k].status);
      EXPECT_EQ(replayed[t].steps[k].control_steps, recorded[t].steps[k].control_steps);
      EXPECT_TRUE(same(replayed[t].steps[k].obs, recorded[t].steps[k].obs));
    }
    ASSERT_EQ(replayed[t].samples.size(), recorded[t].samples.size());
    for (std::size_t i = 0; i < recorded[t].samples.size(); ++i) {
      EXPECT_EQ(replayed[t].samples[i].x_command_m, recorded[t].samples[i].x_command_m);
      EXPECT_EQ(replayed[t].samples[i].x_measured_m, recorded[t].samples[i].x_measured_m);
    }
  }
  // the learner stops where the recorded one stopped, after the last trial
  EXPECT_TRUE(replay.stop()->load());
  EXPECT_FALSE(replay.stop_now()->load());
}

TEST_F(IoRecord, AnotherCommandThanTheRecordedOneIsRefusedNamingThePlace) {
  record();
  ReplayEnv replay(path_);
  core::Rng rng(1);
  replay.reset(rng);
  replay.step(command(1, 0), rng);
  replay.step(command(1, 1), rng);
  try {
    replay.step(command(1, 2) + 1e-12, rng);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_THAT(
        e.what(),
        HasSubstr("trial 1, decision 3: the learner commanded u = 0.0040000000010000005 m"));
    EXPECT_THAT(e.what(), HasSubstr("the recorded run 0.0040000000000000001 m"));
  }
}

TEST_F(IoRecord, AVoidTrialStopsTheReplayInsideIt) {
  const auto recorded = record(/*void_last=*/true);
  const int n = static_cast<int>(recorded[2].steps.size());
  ASSERT_GT(n, 1);
  ReplayEnv replay(path_);
  core::Rng rng(1);
  drive(replay, 2, 40, rng);
  EXPECT_FALSE(replay.stop()->load());
  replay.reset(rng);
  for (int k = 0; k + 1 < n; ++k) replay.step(command(3, k), rng);
  EXPECT_FALSE(replay.stop_now()->load());
  replay.step(command(3, n - 1), rng);  // the last recorded decision of the void trial
  EXPECT_TRUE(replay.stop()->load());
  EXPECT_TRUE(replay.stop_now()->load());
}

TEST_F(IoRecord, ACrashMidTrialLosesOnlyThatTrial) {
  record();
  const std::string whole = bytes();
  // every cut inside the last chunk: two whole trials remain
  ReplayEnv full(path_);
  for (std::size_t cut :
       {whole.size() - 1, whole.size() - 8, whole.size() - 200, whole.size() - 2000}) {
    write(whole.substr(0, cut));
    ReplayEnv r(path_);
    EXPECT_EQ(r.trials(), 2) << "cut at " << cut;
    EXPECT_THAT(r.torn(), HasSubstr("trial 3")) << "cut at " << cut;
  }
}

TEST_F(IoRecord, DamageIsRefusedWithWhereItIs) {
  record();
  const std::string whole = bytes();
  write("not a record at all");
  EXPECT_THAT(load_error(), HasSubstr("not a vrl record (bad magic)"));
  std::string b = whole;
  b[20] ^= 0x01;  // inside the environment's name
  write(b);
  EXPECT_THAT(load_error(), HasSubstr("corrupted header: checksum mismatch"));
  b = whole;
  b[8] = 9;  // the format version
  write(b);
  EXPECT_THAT(load_error(), HasSubstr("format version 9 is not supported"));
  // a byte inside the first trial's events: not the end of the file, so no crash explains it
  const std::size_t first_chunk = whole.find("TRIA");
  ASSERT_NE(first_chunk, std::string::npos);
  b = whole;
  b[first_chunk + 40] ^= 0x10;
  write(b);
  EXPECT_THAT(load_error(), HasSubstr("trial 1 is corrupted (checksum mismatch)"));
  write(whole.substr(0, 30));
  EXPECT_THAT(load_error(), HasSubstr("truncated inside the header"));
  fs::remove(path_);
  EXPECT_THAT(load_error(), HasSubstr("cannot open"));
}

// a record whose checksums hold but whose measurement no sensor gives (NaN, inf) is refused
// naming the trial, before the learner sees it (issue 22 item 7)
TEST_F(IoRecord, ANonFiniteRecordedObservationIsRefusedNamingTheTrial) {
  struct NanAtReset final : Env {
    std::string_view name() const override { return "sim"; }
    Observation reset(core::Rng&) override { return {std::nan(""), 0.0, 0.0, 0.0}; }
    StepResult step(double, core::Rng&) override { return {}; }
    int control_steps_per_decision() const override { return 5; }
    double control_dt_s() const override { return 0.02; }
    std::string_view fault() const override { return {}; }
  } world;
  {
    RecordingEnv rec(world, path_, {"sim", 0.02, 5, "", ""});
    core::Rng rng(1);
    rec.reset(rng);
    rec.end_trial();
    rec.close();
  }
  ReplayEnv replay(path_);
  core::Rng rng(1);
  EXPECT_THAT([&] { replay.reset(rng); },
              testing::ThrowsMessage<BadInput>(HasSubstr("trial 1, decision 0: the recorded reset observation has "
                                                         "theta = nan, which no measurement gives")));
}

TEST_F(IoRecord, NeverWritesOverAFile) {
  write("someone's file");
  SimEnv sim({}, {});
  try {
    RecordingEnv rec(sim, path_, {"sim", 0.02, 5, "", ""});
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot create the record"));
    EXPECT_THAT(e.what(), HasSubstr("File exists"));
  }
  EXPECT_EQ(bytes(), "someone's file");
  EXPECT_THROW(
      RecordingEnv(sim, dir_ / "no" / "such" / "folder" / "io.vrlrec", {"sim", 0.02, 5, "", ""}),
      core::InputError);
}

}  // namespace
}  // namespace vrl::envs
