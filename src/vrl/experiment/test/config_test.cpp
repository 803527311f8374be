#include "vrl/experiment/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "vrl/core/check.h"

namespace vrl::experiment {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

std::string write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("vrl_cfg_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}

TEST(Config, PaperFileIsTheBuiltInDefault) {
  // configs/paper.toml must state every default, so the file and the code cannot drift apart
  const auto from_file = load_config(VRL_SOURCE_DIR "/configs/paper.toml", {});
  const Config defaults;
  EXPECT_EQ(to_toml(from_file), to_toml(defaults));
}

TEST(Config, FastConfigLoads) {
  EXPECT_NO_THROW(load_config(VRL_SOURCE_DIR "/configs/fast.toml", {}));
}

// near-ideal.toml changes the arm's servo and the tracker only: the learner is the paper's
TEST(Config, NearIdealConfigChangesOnlyTheHardware) {
  const auto c = load_config(VRL_SOURCE_DIR "/configs/near-ideal.toml", {});
  EXPECT_EQ(c.hardware.arm.servo.bandwidth_hz, 30.0);
  EXPECT_EQ(c.hardware.arm.servo.command_delay_s, 0.0);
  EXPECT_EQ(c.hardware.tracker.rate_hz, 1000.0);
  EXPECT_EQ(c.hardware.tracker.latency_s, 0.0);
  EXPECT_EQ(c.hardware.tracker.noise_std_m, 0.0);
  EXPECT_EQ(c.hardware.tracker.dropout_prob, 0.0);
  auto back = c;
  const Config defaults;
  back.hardware.arm.servo.bandwidth_hz = defaults.hardware.arm.servo.bandwidth_hz;
  back.hardware.arm.servo.command_delay_s = defaults.hardware.arm.servo.command_delay_s;
  back.hardware.tracker.rate_hz = defaults.hardware.tracker.rate_hz;
  back.hardware.tracker.latency_s = defaults.hardware.tracker.latency_s;
  back.hardware.tracker.noise_std_m = defaults.hardware.tracker.noise_std_m;
  back.hardware.tracker.dropout_prob = defaults.hardware.tracker.dropout_prob;
  EXPECT_EQ(to_toml(back), to_toml(defaults));
}

TEST(Config, RoundTripsThroughItsOwnToml) {
  auto c = load_config("", {"learner.gamma=0.97", "run.env=\"sim\"", "learner.trace_timing=printed"});
  const auto path = write_temp("rt.toml", to_toml(c));
  const auto back = load_config(path, {});
  EXPECT_EQ(back.learner.gamma, 0.97);
  EXPECT_EQ(back.learner.trace_timing, "printed");
  EXPECT_EQ(to_toml(back), to_toml(c));
}

TEST(Config, BadInputNamesTheProblem) {
  EXPECT_THAT([] { load_config(write_temp("u.toml", "[learner]\ngama = 0.9\n"), {}); },
              ThrowsMessage<core::InputError>(HasSubstr("unknown key(s): learner.gama")));
  EXPECT_THAT([] { load_config(write_temp("t.toml", "[learner]\ngamma = \"high\"\n"), {}); },
              ThrowsMessage<core::InputError>(HasSubstr("key 'learner.gamma' must be a number, got a string")));
  EXPECT_THAT([] { load_config("", {"learner.alpha=-1"}); },
              ThrowsMessage<core::InputError>(HasSubstr("learner.alpha must be >= 0 (got -1)")));
  EXPECT_THAT([] { load_config("", {"run.env=\"moon\""}); },
              ThrowsMessage<core::InputError>(HasSubstr("run.env must be \"sim\", \"virtual\" or \"real\"")));
  EXPECT_THAT([] { load_config("", {"timing.decision_dt_s=0.05"}); },
              ThrowsMessage<core::InputError>(HasSubstr("must be a whole number of timing.control_dt_s")));
  EXPECT_THAT([] { load_config(write_temp("m.toml", "[run\nseed = 1\n"), {}); },
              ThrowsMessage<core::InputError>(HasSubstr("m.toml:1:")));
}

}  // namespace
}  // namespace vrl::experiment
