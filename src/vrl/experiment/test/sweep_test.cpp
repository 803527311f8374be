#include "vrl/experiment/sweep.h"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "vrl/core/build_info.h"
#include "vrl/core/check.h"
#include "vrl/experiment/provenance.h"
#include "vrl/test_util/files.h"

namespace vrl::experiment {
namespace {

using vrl::test_util::slurp;
using vrl::test_util::fresh_dir;

namespace fs = std::filesystem;
using ::testing::HasSubstr;



void expect_input_error(const std::function<void()>& f, const std::string& message) {
  try {
    f();
    ADD_FAILURE() << "no error; expected: " << message;
  } catch (const core::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(message));
  }
}

TEST(Sweep, ASetWithSeveralValuesIsAnAxisAndOneValueASetting) {
  SweepSpec s;
  add_sweep_set(s, "learner.gamma=0.9,0.99");
  add_sweep_set(s, "learner.alpha=0.5");
  add_sweep_set(s, "learner.sigmoid=\"a,b\"");  // a quoted string keeps its commas
  ASSERT_EQ(s.axes.size(), 1u);
  EXPECT_EQ(s.axes[0].key, "learner.gamma");
  EXPECT_THAT(s.axes[0].values, ::testing::ElementsAre("0.9", "0.99"));
  EXPECT_THAT(s.sets, ::testing::ElementsAre("learner.alpha=0.5", "learner.sigmoid=\"a,b\""));
  expect_input_error([&] { add_sweep_set(s, "learner.beta"); },
                     "--set 'learner.beta': expected key=value");
  expect_input_error([&] { add_sweep_set(s, "learner.beta=1,,2"); },
                     "--set 'learner.beta=1,,2': an empty value");
  expect_input_error([&] { add_sweep_set(s, "learner.gamma=0.5,0.6"); },
                     "learner.gamma is swept twice");
}

TEST(Sweep, TheGridIsEveryCombinationTheFirstAxisSlowest) {
  SweepSpec s;
  add_sweep_set(s, "learner.gamma=0.9,0.99");
  add_sweep_set(s, "learner.alpha=0.1,0.2,0.3");
  s.cells.push_back({"mine", {"learner.beta=0.5"}});
  const auto cells = sweep_cells(s);
  ASSERT_EQ(cells.size(), 7u);
  EXPECT_EQ(cells[0].name, "learner.gamma=0.9_learner.alpha=0.1");
  EXPECT_EQ(cells[2].name, "learner.gamma=0.9_learner.alpha=0.3");
  EXPECT_EQ(cells[3].name, "learner.gamma=0.99_learner.alpha=0.1");
  EXPECT_THAT(cells[5].sets, ::testing::ElementsAre("learner.gamma=0.99", "learner.alpha=0.3"));
  EXPECT_EQ(cells[6].name, "mine");
  EXPECT_EQ(sweep_cells(SweepSpec{}).front().name, "base");
}

TEST(Sweep, ReadsASweepFileInItsOwnOrderAndNamesItsErrors) {
  const auto dir = fresh_dir("vrl_sweep_file");
  fs::create_directories(dir);
  const auto path = (dir / "grid.toml").string();
  std::ofstream(path) << "set = [\"run.max_trials=7\"]\n[grid]\n\"learner.gamma\" = [0.9, 0.99]\n"
                         "\"learner.alpha\" = [1e-05, 2]\n\"run.env\" = [\"sim\"]\n"
                         "[[cell]]\nname = \"paper\"\nset = [\"learner.beta=0.5\"]\n";
  SweepSpec s;
  read_sweep_file(path, s);
  EXPECT_THAT(s.sets, ::testing::ElementsAre("run.max_trials=7"));
  ASSERT_EQ(s.axes.size(), 3u);
  EXPECT_EQ(s.axes[0].key, "learner.gamma");  // the file's order, not the keys' sorted order
  EXPECT_EQ(s.axes[1].key, "learner.alpha");
  EXPECT_THAT(s.axes[1].values, ::testing::ElementsAre("1e-05", "2"));
  EXPECT_THAT(s.axes[2].values, ::testing::ElementsAre("\"sim\""));
  ASSERT_EQ(s.cells.size(), 1u);
  EXPECT_EQ(s.cells[0].name, "paper");

  std::ofstream(path) << "[grid]\n\"learner.gamma\" = 0.9\n";
  expect_input_error(
      [&] {
        SweepSpec t;
        read_sweep_file(path, t);
      },
      "grid.\"learner.gamma\" must be a non-empty array");
  std::ofstream(path) << "seeds = 3\n";
  expect_input_error(
      [&] {
        SweepSpec t;
        read_sweep_file(path, t);
      },
      "unknown key 'seeds'");
  std::ofstream(path) << "[[cell]]\nname = \"../up\"\n";
  expect_input_error(
      [&] {
        SweepSpec t;
        read_sweep_file(path, t);
      },
      "cell name '../up' may hold only");
  std::ofstream(path) << "[grid\n";
  expect_input_error(
      [&] {
        SweepSpec t;
        read_sweep_file(path, t);
      },
      "grid.toml");
  fs::remove_all(dir);
}

TEST(Sweep, AChainIsParsedOnceAndABadStageNamed) {
  EXPECT_EQ(parse_chain("sim,virtual,real"),
            (std::vector<EnvKind>{EnvKind::kSim, EnvKind::kVirtual, EnvKind::kReal}));
  EXPECT_THAT([] { parse_chain("sim,moon"); },
              ::testing::ThrowsMessage<core::InputError>(::testing::StrEq("sweep: stage 'moon' is not one of sim, virtual, real")));
}

TEST(Sweep, ABadCellIsRefusedBeforeAnythingRuns) {
  const auto dir = fresh_dir("vrl_sweep_bad");
  SweepSpec s;
  add_sweep_set(s, "learner.lambda=0.5,2");
  SweepOptions o;
  o.out_dir = dir.string();
  o.seeds = 1;
  expect_input_error([&] { run_sweep(s, o); },
                     "sweep: cell 'learner.lambda=2': config: learner.lambda must be in [0, 1]");
  EXPECT_FALSE(fs::exists(dir));
}

// the cells' runs are the same runs `vrl learn` makes, and the table repeats their summaries
TEST(Sweep, RunsEveryCellAndSeedAndTabulatesThem) {
  const auto dir = fresh_dir("vrl_sweep_run");
  SweepSpec s;
  add_sweep_set(s, "run.max_trials=6");
  add_sweep_set(s, "run.trace_seconds=1");
  add_sweep_set(s, "learner.gamma=0.9,0.99");
  SweepOptions o;
  o.out_dir = dir.string();
  o.seeds = 2;
  o.stages = {EnvKind::kSim, EnvKind::kVirtual};
  o.runner.jobs = 2;
  const auto table = run_sweep(s, o);
  ASSERT_EQ(table["cells"].size(), 2u);
  const auto& cell = table["cells"][1];
  EXPECT_EQ(cell["name"], "learner.gamma=0.99");
  EXPECT_EQ(cell["settings"]["learner.gamma"], "0.99");
  ASSERT_EQ(cell["stages"].size(), 2u);
  EXPECT_EQ(cell["stages"][1]["stage"], "virtual");
  for (int seed = 1; seed <= 2; ++seed) {
    const auto sum = nlohmann::json::parse(
        slurp(dir / fmt::format("runs/learner.gamma=0.99/seed{}/virtual/summary.json", seed)));
    EXPECT_EQ(cell["stages"][1]["trials"][seed - 1], sum["trials"]);
    EXPECT_EQ(sum["seed"], seed);
    // the virtual stage continued from the same seed's sim model
    EXPECT_THAT(sum["init_model"]["path"].get<std::string>(),
                HasSubstr(fmt::format("gamma=0.99/seed{}/sim/model.vrlm", seed)));
  }
  // one learning run with the cell's settings makes the same trials, byte for byte
  const auto c = load_config(
      "", {"run.max_trials=6", "run.trace_seconds=1", "learner.gamma=0.99", "run.seed=2"});
  auto env = make_env(c);
  RunOptions ro;
  ro.out_dir = (dir / "alone").string();
  run_learning(c, *env, ro);
  EXPECT_EQ(slurp(dir / "alone/trials.csv"),
            slurp(dir / "runs/learner.gamma=0.99/seed2/sim/trials.csv"));
  EXPECT_EQ(slurp(dir / "alone/model.vrlm"),
            slurp(dir / "runs/learner.gamma=0.99/seed2/sim/model.vrlm"));
  fs::remove_all(dir / "alone");
  const auto csv = slurp(dir / "sweep.csv");
  EXPECT_THAT(csv, HasSubstr("cell,learner.gamma,seed,stage,trials,reached\n"));
  EXPECT_THAT(csv, HasSubstr("learner.gamma=0.9,0.9,2,virtual,"));
  EXPECT_THAT(slurp(dir / "sweep.md"),
              HasSubstr("| learner.gamma=0.9 | sim | 6 (cap), 6 (cap) | 6.0 | 6.0–6.0 |"));
  EXPECT_TRUE(fs::exists(dir / "figures/sweep.gp"));
  const auto index = slurp(dir / "index.md");
  EXPECT_THAT(index, HasSubstr("| run.max_trials | 6 | 30000 |"));
  EXPECT_THAT(index, ::testing::Not(HasSubstr("| learner.alpha |")));  // only what differs
  EXPECT_EQ(table["provenance"]["build_flags"], std::string(core::build_flags()));

  // a second sweep never mixes into the first; --resume reuses every finished stage
  expect_input_error([&] { run_sweep(s, o); }, "pass --resume to continue the sweep in it");
  const auto before = slurp(dir / "runs/learner.gamma=0.9/seed1/virtual/trials.csv");
  int reused = 0;
  o.resume = true;
  o.runner.on_stage_end = [&](const StageResult& r) { reused += r.resumed ? 1 : 0; };
  const auto again = run_sweep(s, o);
  EXPECT_EQ(reused, 8);
  EXPECT_EQ(again["cells"], table["cells"]);
  EXPECT_EQ(slurp(dir / "runs/learner.gamma=0.9/seed1/virtual/trials.csv"), before);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vrl::experiment
