#include "vrl/experiment/study.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <map>
#include <mutex>

#include "vrl/core/check.h"
#include "vrl/test_util/files.h"
#include "crash_at.h"

namespace vrl::experiment {
namespace {

using vrl::test_util::slurp;

namespace fs = std::filesystem;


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
  // trial counts are whole numbers in the tables, as the paper prints them, not JSON's "4.0"
  for (const char* md : {"table1.md", "index.md"}) {
    EXPECT_THAT(slurp(dir / md), ::testing::HasSubstr("| real_only | 4 (cap), 4 (cap) | 4 | 4–4 | 1021 |")) << md;
  }
  fs::remove_all(dir);
}

// a count as the tables show it: whole, or a median halfway between two
TEST(Study, CountsAreShownAsWholeNumbers) {
  EXPECT_EQ(count_text(nlohmann::json(1722.0)), "1722");
  EXPECT_EQ(count_text(nlohmann::json(1708.5)), "1708.5");
  EXPECT_EQ(count_text(nlohmann::json(11)), "11");
  EXPECT_EQ(count_text(nlohmann::json(nullptr)), "-");
}

// --resume: finished stages are taken from their folders untouched; a missing, interrupted or
// differently configured stage runs again, and so does every later stage of its chain
TEST(Study, ResumeReusesFinishedStagesAndRunsTheRest) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_resume_" + std::to_string(getpid()));
  fs::remove_all(dir);
  Config c;
  c.run.max_trials = 3;
  c.run.trace_seconds = 1.0;
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 2;
  run_table1(c, o);
  const auto sim_trials = dir / "runs/sim_then_real/seed1/sim/trials.csv";
  const auto before = slurp(sim_trials);
  const auto real_only = dir / "runs/real_only/seed1/real/summary.json";
  const auto real_only_before = slurp(real_only);

  // the virtual stage of seed 1 was interrupted, and seed 2 is new
  const auto vsum = dir / "runs/virtual_then_real/seed1/virtual/summary.json";
  auto text = slurp(vsum);
  const std::string was = "\"interrupted\": false";
  const auto at = text.find(was);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, was.size(), "\"interrupted\": true");
  std::ofstream(vsum, std::ios::trunc) << text;

  std::mutex mu;
  std::map<std::string, bool> resumed;
  o.seeds = 2;
  o.resume = true;
  o.on_stage_end = [&](const StageResult& r) {
    std::lock_guard<std::mutex> lock(mu);
    resumed[r.condition + "/" + std::to_string(r.seed) + "/" + std::string(to_string(r.stage))] = r.resumed;
  };
  const auto table = run_table1(c, o);
  ASSERT_EQ(resumed.size(), 10u);
  EXPECT_TRUE(resumed["real_only/1/real"]);
  EXPECT_TRUE(resumed["sim_then_real/1/sim"]);
  EXPECT_TRUE(resumed["sim_then_real/1/real"]);
  EXPECT_FALSE(resumed["virtual_then_real/1/virtual"]);
  EXPECT_FALSE(resumed["virtual_then_real/1/real"]);  // its initial model was made again
  for (const char* k : {"real_only/2/real", "sim_then_real/2/sim", "virtual_then_real/2/virtual"}) {
    EXPECT_FALSE(resumed[k]) << k;
  }
  EXPECT_EQ(slurp(sim_trials), before);
  EXPECT_EQ(slurp(real_only), real_only_before);
  EXPECT_EQ(table["conditions"][0]["trials"].size(), 2u);
  EXPECT_EQ(table["time"]["stages_resumed"], 3);
  EXPECT_EQ(table["time"]["stages"].size(), 10u);
  EXPECT_THAT(slurp(dir / "index.md"), ::testing::HasSubstr("3 stages were taken from an earlier run"));

  // a copied study folder resumes from itself (recorded paths name the original folder)
  const auto copy = fs::path(dir.string() + "_copy");
  fs::remove_all(copy);
  fs::copy(dir, copy, fs::copy_options::recursive);
  resumed.clear();
  o.out_dir = copy.string() + "/";
  run_table1(c, o);
  ASSERT_EQ(resumed.size(), 10u);
  for (const auto& [k, r] : resumed) EXPECT_TRUE(r) << k;
  fs::remove_all(copy);
  o.out_dir = dir.string();

  // other settings: nothing is reused
  c.learner.alpha = 0.25;
  resumed.clear();
  run_table1(c, o);
  for (const auto& [k, r] : resumed) EXPECT_FALSE(r) << k;
  fs::remove_all(dir);
}


Config tiny(int trials) {
  Config c;
  c.run.max_trials = trials;
  c.run.trace_seconds = 1.0;
  return c;
}

std::map<std::string, int> resumed_trials(const Config& c, StudyOptions o) {
  std::mutex mu;
  std::map<std::string, int> out;  // -1 when the stage ran
  o.on_stage_end = [&](const StageResult& r) {
    std::lock_guard<std::mutex> lock(mu);
    out[r.condition + "/" + std::string(to_string(r.stage))] = r.resumed ? r.summary.trials : -1;
  };
  run_table1(c, o);
  return out;
}

// the case: a finished study with a cap of 3, then one with a cap of 6 whose stage
// crashes after 2 trials (config.toml was the new one, summary.json still the old one), then
// --resume again: the crashed stage must run again, not pass as finished with 3 trials
TEST(Study, ResumeNeverTakesAnEarlierRunsSummaryForACrashedOne) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_crash_" + std::to_string(getpid()));
  fs::remove_all(dir);
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 1;
  run_table1(tiny(3), o);
  o.resume = true;
  CrashAt crash(2);
  o.observer_for = [&](const std::string& cond, int, EnvKind stage) -> RunObserver* {
    return cond == "sim_then_real" && stage == EnvKind::kSim ? &crash : nullptr;
  };
  EXPECT_THROW(run_table1(tiny(6), o), core::InputError);
  o.observer_for = nullptr;
  const auto r = resumed_trials(tiny(6), o);
  EXPECT_EQ(r.at("sim_then_real/sim"), -1);
  EXPECT_EQ(r.at("sim_then_real/real"), -1);
  fs::remove_all(dir);
}

// folders left by an older vrl (or copied by hand) whose files do not belong together: a
// summary whose config hash is not its config.toml's, or a trials.csv shorter than the summary
TEST(Study, ResumeChecksARunsFilesAgainstEachOther) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_proof_" + std::to_string(getpid()));
  fs::remove_all(dir);
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 1;
  run_table1(tiny(3), o);
  o.resume = true;
  // a config.toml of other settings beside the summary: what a crash left before the fix
  const auto sim = dir / "runs/sim_then_real/seed1/sim";
  {
    Config other = tiny(6);
    other.run.env = EnvKind::kSim;
    std::ofstream(sim / "config.toml", std::ios::trunc) << to_toml(other);
  }
  // with the cap of 6 the sim stage's config matches its config.toml, not its summary
  auto r = resumed_trials(tiny(6), o);
  EXPECT_EQ(r.at("sim_then_real/sim"), -1);
  fs::remove_all(dir);
  // a trials.csv that lost its last row
  o.resume = false;
  run_table1(tiny(3), o);
  o.resume = true;
  const auto real = dir / "runs/real_only/seed1/real/trials.csv";
  auto csv = slurp(real);
  csv.erase(csv.rfind('\n', csv.size() - 2) + 1);
  std::ofstream(real, std::ios::trunc) << csv;
  r = resumed_trials(tiny(3), o);
  EXPECT_EQ(r.at("real_only/real"), -1);
  EXPECT_EQ(r.at("sim_then_real/sim"), 3);  // the untouched stages are still reused
  fs::remove_all(dir);
}

// one study per folder: without --resume a folder with files is refused; --force empties a
// study's folder, but refuses, removing nothing, when it holds anything a study does not write
TEST(Study, AnOutputFolderHoldsOneStudy) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_claim_" + std::to_string(getpid()));
  fs::remove_all(dir);
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 2;
  run_table1(tiny(1), o);
  EXPECT_THAT([&] { run_table1(tiny(1), o); },
              ::testing::ThrowsMessage<core::InputError>(::testing::AllOf(
                  ::testing::HasSubstr("already holds files"), ::testing::HasSubstr("--resume"),
                  ::testing::HasSubstr("--force"))));
  std::ofstream(dir / "runs/real_only/seed1/real/notes.txt") << "mine";
  o.force = true;
  EXPECT_THAT([&] { run_table1(tiny(1), o); },
              ::testing::ThrowsMessage<core::InputError>(::testing::AllOf(
                  ::testing::HasSubstr("runs/real_only/seed1/real/notes.txt"),
                  ::testing::HasSubstr("nothing was removed"))));
  EXPECT_TRUE(fs::exists(dir / "index.md"));
  fs::remove(dir / "runs/real_only/seed1/real/notes.txt");
  std::ofstream(dir / "index.md", std::ios::app) << "an old page";
  run_table1(tiny(1), o);
  EXPECT_THAT(slurp(dir / "index.md"), ::testing::Not(::testing::HasSubstr("an old page")));
  fs::remove_all(dir);
}

// a full disk ends the study naming the file (index.md was left empty, and the study exited 0)
TEST(Study, AFailedWriteEndsTheStudyNamingTheFile) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_full_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::create_symlink("/dev/full", dir / "index.md.tmp");
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 2;
  o.resume = true;  // the folder is not empty
  EXPECT_THAT([&] { run_table1(tiny(1), o); },
              ::testing::ThrowsMessage<core::InputError>(::testing::HasSubstr((dir / "index.md").string())));
  EXPECT_FALSE(fs::exists(dir / "index.md"));
  fs::remove_all(dir);
}

// a stage's config must be one that reads back: run.seed >= 0
TEST(Study, RejectsANegativeFirstSeed) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_seed_" + std::to_string(getpid()));
  fs::remove_all(dir);
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.first_seed = -5;
  EXPECT_THAT([&] { run_table1(tiny(1), o); },
              ::testing::ThrowsMessage<core::InputError>(::testing::HasSubstr("--first-seed must be in [0, ")));
  EXPECT_FALSE(fs::exists(dir));
  fs::remove_all(dir);
}

// more workers than chains only wait; a huge --jobs used to end in an abort
TEST(Study, MoreJobsThanChainsRunsWithOnePerChain) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_jobs_" + std::to_string(getpid()));
  fs::remove_all(dir);
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  o.jobs = 100000;
  const auto table = run_table1(tiny(1), o);
  EXPECT_EQ(table["time"]["jobs"], 3);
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

Config tiny_study() {
  Config c;
  c.run.max_trials = 3;
  c.run.trace_seconds = 1.0;
  return c;
}

// gnuplot runs without a shell and paths are quoted for gnuplot: a folder with an apostrophe
// used to fail every figure while the study exited 0
TEST(Study, FiguresRenderUnderAPathWithAnApostrophe) {
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) GTEST_SKIP() << "gnuplot is not installed";
  const auto dir = fs::temp_directory_path() / ("vrl_study_it's_" + std::to_string(getpid()));
  fs::remove_all(dir);
  StudyOptions o;
  o.out_dir = dir.string();
  o.seeds = 2;
  o.jobs = 2;
  ASSERT_NO_THROW(run_table1(tiny_study(), o));
  for (const char* f : {"fig6_virtual_learning", "fig7_virtual_trace", "fig8_real_learning", "fig9_real_trace"}) {
    for (const char* ext : {".png", ".svg"}) {
      const auto p = dir / "figures" / (std::string(f) + ext);
      EXPECT_TRUE(fs::exists(p) && fs::file_size(p) > 1000) << p;
    }
  }
  // the learning curves: a linear trial axis as the paper's, hold times autoscaled, and every
  // seed its own colour
  const auto fig6 = slurp(dir / "figures/fig6_virtual_learning.gp");
  const auto fig8 = slurp(dir / "figures/fig8_real_learning.gp");
  for (const auto& gp : {fig6, fig8}) {
    EXPECT_THAT(gp, ::testing::Not(::testing::HasSubstr("logscale")));
    EXPECT_THAT(gp, ::testing::HasSubstr("set yrange [0:*]"));
  }
  EXPECT_THAT(fig6, ::testing::HasSubstr("lc rgb '#0072b2' title 'seed 1'"));
  EXPECT_THAT(fig6, ::testing::HasSubstr("lc rgb '#d55e00' title 'seed 2'"));
  EXPECT_THAT(slurp(dir / "index.md"), ::testing::Not(::testing::HasSubstr("gnuplot failed")));
  // Fig. 8's key sits beside each panel, where it covers no curve
  EXPECT_THAT(fig8, ::testing::HasSubstr("set key outside right top"));
  EXPECT_THAT(fig8, ::testing::Not(::testing::HasSubstr("set key top left")));
  EXPECT_FALSE(fs::exists(dir / "figures/fig8_real_learning.png.tmp"));
  fs::remove_all(dir);
}

// a one-seed tiny study into DIR/out with `script` as the gnuplot on PATH; what it threw
std::string study_with_gnuplot(const fs::path& dir, const std::string& script) {
  fs::remove_all(dir);
  const auto bin = dir / "bin";
  fs::create_directories(bin);
  std::ofstream(bin / "gnuplot") << script;
  fs::permissions(bin / "gnuplot", fs::perms::owner_all);
  const std::string old_path = std::getenv("PATH") != nullptr ? std::getenv("PATH") : "";
  setenv("PATH", (bin.string() + ":" + old_path).c_str(), 1);
  StudyOptions o;
  o.out_dir = (dir / "out").string();
  o.seeds = 1;
  o.jobs = 2;
  std::string error = "(nothing thrown)";
  try {
    run_table1(tiny_study(), o);
  } catch (const core::InputError& e) {
    error = e.what();
  }
  setenv("PATH", old_path.c_str(), 1);
  return error;
}

// gnuplot exits 0 when its output cannot be written (a full disk leaves a 0-byte or cut PNG):
// each figure file is checked itself, named when torn, and never left in place torn
TEST(Study, ATornFigureIsNamedAndNotKept) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_tornplot_" + std::to_string(getpid()));
  // every output 0 bytes but fig6's PNG, which is cut after its signature; exit 0
  const auto error = study_with_gnuplot(
      dir, "#!/bin/sh\n"
           "sed -n \"s/^set output '\\(.*\\)'$/\\1/p\" \"$1\" | while read -r f; do\n"
           "  case $f in *fig6*.png.tmp) printf '\\211PNG\\r\\n\\032\\nIHDR' >\"$f\" ;; *) : >\"$f\" ;; esac\n"
           "done\nexit 0\n");
  const auto fig = dir / "out" / "figures";
  EXPECT_THAT(error, ::testing::HasSubstr(fmt::format("writing '{}' failed: it is a PNG cut off after 12 bytes (a full disk?)",
                                                      (fig / "fig6_virtual_learning.png").string())));
  EXPECT_THAT(error, ::testing::HasSubstr(fmt::format("writing '{}' failed: it is empty",
                                                      (fig / "fig8_real_learning.svg").string())));
  EXPECT_TRUE(fs::exists(dir / "out/index.md"));
  for (const char* f : {"fig6_virtual_learning", "fig7_virtual_trace", "fig8_real_learning", "fig9_real_trace"}) {
    for (const char* ext : {".png", ".svg", ".png.tmp", ".svg.tmp"}) {
      EXPECT_FALSE(fs::exists(fig / (std::string(f) + ext))) << f << ext;
    }
  }
  fs::remove_all(dir);
}

// a figure that cannot be made fails the command (after every other file is written)
TEST(Study, AFailedFigureFailsTheStudy) {
  const auto dir = fs::temp_directory_path() / ("vrl_study_badplot_" + std::to_string(getpid()));
  EXPECT_THAT(study_with_gnuplot(dir, "#!/bin/sh\necho 'no terminal here' >&2\nexit 3\n"),
              ::testing::HasSubstr("gnuplot failed on fig6_virtual_learning"));
  EXPECT_TRUE(fs::exists(dir / "out/index.md"));
  EXPECT_THAT(slurp(dir / "out/figures/fig6_virtual_learning.log"), ::testing::HasSubstr("no terminal here"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vrl::experiment
