#include "vrl/experiment/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "vrl/core/check.h"
#include "vrl/core/config.h"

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

// the other worlds change the stand-ins only: the learner and the task are the defaults
TEST(Config, NearIdealConfigChangesOnlyTheHardware) {
  const auto c = load_config(VRL_SOURCE_DIR "/configs/near-ideal.toml", {});
  EXPECT_EQ(c.hardware.arm.servo.bandwidth_hz, 30.0);
  EXPECT_EQ(c.hardware.arm.servo.command_delay_s, 0.0);
  EXPECT_EQ(c.hardware.tracker.rate_hz, 1000.0);
  EXPECT_EQ(c.hardware.tracker.noise_std_m, 0.0);
  EXPECT_EQ(c.hardware.arm.pole.rod_inertia_kgm2, 0.0);  // eq. (1)'s point mass
  auto back = c;
  const Config defaults;
  back.hardware = defaults.hardware;
  EXPECT_EQ(to_toml(back), to_toml(defaults));
}

// configs/laggy.toml pins the world of vrl's first sessions: the hardware libraries' own
// defaults, so that it stays the same while the calibrated default moves
TEST(Config, LaggyConfigIsTheLibrariesDefaultHardware) {
  const auto c = load_config(VRL_SOURCE_DIR "/configs/laggy.toml", {});
  Config expect;
  expect.hardware = envs::HardwareParams{};
  EXPECT_EQ(to_toml(c), to_toml(expect));
  EXPECT_EQ(c.hardware.arm.servo.bandwidth_hz, 6.0);
  EXPECT_EQ(c.hardware.tracker.latency_s, 0.01);
}

TEST(Config, RoundTripsThroughItsOwnToml) {
  auto c = load_config("", {"learner.gamma=0.97", "run.env=\"sim\"", "learner.trace_timing=printed"});
  const auto path = write_temp("rt.toml", to_toml(c));
  const auto back = load_config(path, {});
  EXPECT_EQ(back.learner.gamma, 0.97);
  EXPECT_EQ(back.learner.trace_timing, learning::TraceTiming::kPrinted);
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
  // a period far outside what a robot or its simulation keeps is refused, not only one <= 0
  EXPECT_THAT([] { load_config("", {"timing.physics_dt_s=1e-308"}); },
              ThrowsMessage<core::InputError>(HasSubstr("timing.physics_dt_s must be in [1e-05, 0.01] s (got 1e-308)")));
  EXPECT_THAT([] { load_config("", {"timing.physics_dt_s=0.05"}); },
              ThrowsMessage<core::InputError>(HasSubstr("timing.physics_dt_s must be in [1e-05, 0.01] s (got 0.05)")));
  EXPECT_THAT([] { load_config("", {"timing.control_dt_s=1e-6", "timing.physics_dt_s=1e-6"}); },
              ThrowsMessage<core::InputError>(HasSubstr("timing.physics_dt_s must be in")));
  EXPECT_THAT([] { load_config("", {"timing.decision_dt_s=1e-4"}); },
              ThrowsMessage<core::InputError>(HasSubstr("timing.decision_dt_s must be in [0.001, 10] s (got 0.0001)")));
  EXPECT_THAT([] { load_config(write_temp("m.toml", "[run\nseed = 1\n"), {}); },
              ThrowsMessage<core::InputError>(HasSubstr("m.toml:1:")));
}

// collects the name of every numeric setting, so that a setting added later is checked too
struct NumericKeys {
  std::vector<std::string> doubles, ints;
  void operator()(std::string_view k, double&, std::string_view = {}) { doubles.emplace_back(k); }
  void operator()(std::string_view k, int&, std::string_view = {}) { ints.emplace_back(k); }
  void operator()(std::string_view, std::int64_t&, std::string_view = {}) {}
  void operator()(std::string_view, bool&, std::string_view = {}) {}
  void operator()(std::string_view, std::string&, std::string_view = {}) {}
  template <core::Choice E>
  void operator()(std::string_view, E&, std::string_view = {}) {}
};

std::string load_error(const std::string& assignment) {
  try {
    load_config("", {assignment});
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

// Every setting has a plausible range: an absurd value is refused at load, naming the key and
// its range, instead of passing and aborting later on an internal check. (net.* are checked by
// net::validate, in net's tests.)
TEST(Config, EverySettingHasAPlausibleRange) {
  Config c;
  NumericKeys keys;
  visit(keys, c);
  ASSERT_GT(keys.doubles.size(), 50u);
  for (const auto& k : keys.doubles) {
    if (k.rfind("net.", 0) == 0) continue;
    for (const char* v : {"1e300", "-1e300"}) {
      const auto e = load_error(k + "=" + v);
      EXPECT_THAT(e, HasSubstr(k)) << k << "=" << v;
      EXPECT_THAT(e, HasSubstr("must be")) << k << "=" << v;
    }
  }
  for (const auto& k : keys.ints) {
    if (k.rfind("net.", 0) == 0) continue;
    for (const char* v : {"2147483647", "-2147483648"}) {
      if (k == "run.checkpoint_every" && v[0] != '-') continue;  // "never" is a fair request
      EXPECT_THAT(load_error(k + "=" + v), HasSubstr(k)) << k << "=" << v;
    }
  }
}

// the values of issue 10 that passed validation and then aborted inside a run
TEST(Config, OutOfRangeValuesNameKeyRangeAndValue) {
  EXPECT_EQ(load_error("learner.mu_theta=1e200"),
            "config: learner.mu_theta must be in (0, 1e6] (got 1e+200)");
  EXPECT_EQ(load_error("device.noise_std_m=1e154"),
            "config: device.noise_std_m must be in [0, 1] (got 1e+154)");
  EXPECT_EQ(load_error("tracker.noise_std_m=1e160"),
            "config: tracker.noise_std_m must be in [0, 1] (got 1e+160)");
  EXPECT_EQ(load_error("task.theta0_std_deg=1e160"),
            "config: task.theta0_std_deg must be in [0, 90] (got 1e+160)");
}

}  // namespace
}  // namespace vrl::experiment
