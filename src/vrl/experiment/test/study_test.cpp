#include "vrl/experiment/study.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "vrl/core/check.h"

namespace vrl::experiment {
namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(Study, ShortTable1RunsEndToEnd) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_" + std::to_string(getpid()));
  fs::remove_all(dir);
  Config c;
  c.run.max_trials = 4;  // each stage stops at the cap: this checks the plumbing, not learning
  c.run.trace_seconds = 1.0;
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 2;
  o.jobs = 2;
  const auto table = run_table1(c, o);
  ASSERT_EQ(table["conditions"].size(), 3u);
  const char* names[] = {"real_only", "sim_then_real", "virtual_then_real"};
  const double paper[] = {1021, 401, 11};
  for (int i = 0; i < 3; ++i) {
    const auto& row = table["conditions"][i];
    EXPECT_EQ(row["name"], names[i]);
    EXPECT_EQ(row["trials"].size(), 2u);
    EXPECT_EQ(row["trials"][0], 4);
    EXPECT_EQ(row["median"], 4.0);
    EXPECT_EQ(row["paper"], paper[i]);
  }
  for (const char* f : {"table1.json", "table1.csv", "table1.md", "index.md", "config.toml",
                        "figures/fig6_virtual_learning.gp", "figures/fig9_real_trace.gp"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  // the real stage after virtual space continued from the virtual stage's model
  const auto real = slurp(dir / "runs/virtual_then_real/seed1/real/summary.json");
  EXPECT_THAT(real, ::testing::HasSubstr("runs/virtual_then_real/seed1/virtual/model.vrlm"));
  EXPECT_THAT(slurp(dir / "table1.md"), ::testing::HasSubstr("| real_only | 4 (cap), 4 (cap) | 4.0 |"));
  fs::remove_all(dir);
}

TEST(Study, RejectsZeroSeeds) {
  StudyOptions o;
  o.out_dir = "/tmp/unused";
  o.seeds = 0;
  const Config c;
  EXPECT_THAT([&] { run_table1(c, o); },
              ::testing::ThrowsMessage<core::InputError>(::testing::HasSubstr("--seeds must be >= 1")));
}

}  // namespace
}  // namespace vrl::experiment
