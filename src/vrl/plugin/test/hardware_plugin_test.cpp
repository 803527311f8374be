// The hardware plugin loader: a lab's library runs the virtual and the real stage byte for byte as
// the stand-ins do (its arm forwards to them), and every library that must not run is refused with
// a message naming the file and the reason.

#include "vrl/plugin/hardware_plugin.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "vrl/experiment/learn.h"
#include "vrl/test_util/files.h"

namespace vrl::plugin {
namespace {

using ::testing::HasSubstr;
using vrl::test_util::fresh_dir;
using vrl::test_util::slurp;

experiment::Config stage(const char* env, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = {std::string("run.env=\"") + env + "\"", "run.seed=6",
                                "run.max_trials=4"};
  o.insert(o.end(), extra.begin(), extra.end());
  return experiment::load_config("", o);
}

std::string refusal(const std::string& path) {
  try {
    HardwarePlugin p(path);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(HardwarePlugin, ALabsLibraryRunsTheVirtualAndTheRealStageAsTheStandInsDo) {
  const HardwarePlugin plugin(VRL_LAB_PLUGIN);
  EXPECT_EQ(plugin.name(), "vrl test lab");
  for (const char* env : {"virtual", "real"}) {
    const auto c = stage(env);
    const auto a = fresh_dir(std::string("standins-") + env),
               b = fresh_dir(std::string("plugin-") + env);
    {
      auto world = experiment::make_env(c);
      experiment::RunOptions o;
      o.out_dir = a.string();
      experiment::run_learning(c, *world, o);
    }
    {
      auto world = plugin.make_env(c);
      ASSERT_NE(world, nullptr);
      EXPECT_EQ(world->name(), env);
      experiment::RunOptions o;
      o.out_dir = b.string();
      const auto s = experiment::run_learning(c, *world, o);
      EXPECT_EQ(s.trials, 4);
      EXPECT_EQ(s.faults, 0);
    }
    for (const char* f : {"trials.csv", "model.vrlm", "trace.csv", "config.toml"}) {
      EXPECT_EQ(slurp(a / f), slurp(b / f)) << env << " " << f;
    }
  }
}

TEST(HardwarePlugin, SaysWhatItBuildsAndWhatItRefuses) {
  const HardwarePlugin plugin(VRL_LAB_PLUGIN);
  try {
    plugin.make_env(stage("sim"));
    ADD_FAILURE() << "the sim stage from a plugin that does not build it";
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("hardware plugin 'vrl test lab' ("));
    EXPECT_THAT(e.what(), HasSubstr(") does not build the sim stage"));
  }
  // the factory's own refusal reaches the user as it wrote it
  try {
    plugin.make_env(stage("real", {"hardware.warmup_s=2"}));
    ADD_FAILURE() << "a setting the lab's factory refuses";
  } catch (const core::InputError& e) {
    EXPECT_STREQ(
        e.what(),
        "hardware plugin 'vrl test lab': the lab's tracker needs a warm-up of at most 1 s");
  }
  const auto p = plugin.provenance();
  EXPECT_EQ(p["name"], "vrl test lab");
  EXPECT_TRUE(std::filesystem::path(p["path"].get<std::string>()).is_absolute());
  EXPECT_EQ(p["bytes"].get<std::uintmax_t>(), std::filesystem::file_size(VRL_LAB_PLUGIN));
  EXPECT_EQ(p["fnv1a64"].get<std::string>().size(), 16u);
}

TEST(HardwarePlugin, RefusesEveryLibraryThatMustNotRunNamingTheReason) {
  EXPECT_EQ(refusal("/nonexistent/libnothing.so"),
            "hardware plugin '/nonexistent/libnothing.so': no such file");
  EXPECT_THAT(
      refusal(VRL_NOT_A_PLUGIN),
      HasSubstr(
          "not a vrl hardware plugin (no vrl_plugin_abi; declare it with VRL_HARDWARE_PLUGIN)"));
  EXPECT_THAT(refusal(VRL_WRONG_ABI_PLUGIN),
              HasSubstr("it speaks plugin ABI " + std::to_string(kAbi + 1) + ", this vrl speaks " +
                        std::to_string(kAbi)));
  // the plugin's own compile is compared, not its copy of vrl's recorded flags
  EXPECT_THAT(refusal(VRL_OTHER_COMPILER_PLUGIN),
              HasSubstr("it was compiled with 'compiler 0.0 (a test)', this vrl with 'compiler " __VERSION__));
  // a file that is not a shared library at all
  const auto dir = fresh_dir("not-elf");
  std::filesystem::create_directories(dir);
  const auto text = dir / "libtext.so";
  std::ofstream(text) << "not a library\n";
  ASSERT_TRUE(std::filesystem::is_regular_file(text));
  const auto why = refusal(text.string());
  EXPECT_THAT(why, HasSubstr("hardware plugin '" + text.string() + "': cannot load it: "));
}

}  // namespace
}  // namespace vrl::plugin
