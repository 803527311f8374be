#include "vrl/experiment/provenance.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "vrl/core/build_info.h"
#include "vrl/experiment/learn.h"

namespace vrl::experiment {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(Provenance, TheCommandLineReadsBackInAShell) {
  const char* argv[] = {"vrl", "learn", "--set", "run.env=\"sim\"", "--out", "my runs/it's"};
  EXPECT_EQ(command_line_text(6, argv),
            "vrl learn --set 'run.env=\"sim\"' --out 'my runs/it'\\''s'");
}

TEST(Provenance, NamesTheBuildTheMachineAndTheTime) {
  const auto p = provenance_json("vrl learn");
  EXPECT_EQ(p["version"], core::version());
  EXPECT_THAT(p["build_flags"].get<std::string>(), HasSubstr("-ffp-contract=off"));
  EXPECT_EQ(p["command_line"], "vrl learn");
  EXPECT_TRUE(provenance_json("")["command_line"].is_null());
  EXPECT_THAT(p["utc_date"].get<std::string>(),
              ::testing::MatchesRegex("20[0-9][0-9]-[0-9][0-9]-[0-9][0-9]T.*Z"));
  EXPECT_FALSE(p["host"].get<std::string>().empty());
  EXPECT_FALSE(p["cpu"].get<std::string>().empty());
}

TEST(Provenance, ListsOnlyTheSettingsThatDifferFromTheDefaults) {
  const Config defaults;
  EXPECT_TRUE(changed_settings(defaults).empty());
  const auto c = load_config("", {"learner.gamma=0.5", "run.env=virtual"});
  const auto changed = changed_settings(c);
  ASSERT_EQ(changed.size(), 2u);
  EXPECT_EQ(changed[0].first, "learner.gamma");
  EXPECT_EQ(changed[0].second, "0.5");
  EXPECT_EQ(changed[1].first, "run.env");
  EXPECT_THAT(provenance_markdown(provenance_json("x"), c),
              HasSubstr("| run.env | 'virtual' | 'sim' |"));
}

TEST(Provenance, EverySummaryRecordsIt) {
  const auto dir = fs::temp_directory_path() / ("vrl_prov_" + std::to_string(getpid()));
  fs::remove_all(dir);
  const auto c = load_config("", {"run.max_trials=2", "run.trace_seconds=1"});
  auto env = make_env(c);
  RunOptions ro;
  ro.out_dir = dir.string();
  ro.command_line = "vrl learn --max-trials 2";
  run_learning(c, *env, ro);
  std::ifstream f(dir / "summary.json");
  const auto j = nlohmann::json::parse(f);
  EXPECT_EQ(j["provenance"]["command_line"], "vrl learn --max-trials 2");
  EXPECT_EQ(j["provenance"]["version"], core::version());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vrl::experiment
