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
              HasSubstr("| learner.gamma=0.9 | sim | 6 (cap), 6 (cap) | 6 | 6–6 |"));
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

// a plan file is read as any input: a chain's name and seed are checked before anything is
// written, so a name cannot reach out of the plan's root and a seed is never wrapped
TEST(Sweep, APlanTaskChecksItsChainsNameAndSeed) {
  const auto root = fresh_dir("plan");
  const auto sub = root / "slurm" / "1";
  fs::create_directories(sub / "status");
  const auto config = to_toml(load_config("", {"run.max_trials=1"}));
  const auto task_with = [&](const nlohmann::json& name, const nlohmann::json& seed) {
    nlohmann::json plan = {{"format", "vrl-plan/1"}, {"root", root.string()}};
    plan["chains"] = nlohmann::json::array();
    plan["chains"].push_back({{"name", name}, {"seed", seed}, {"stages", {"sim"}}, {"config", config}});
    std::ofstream(sub / "plan.json") << plan.dump(1);
    return [&sub] { return run_plan_task((sub / "plan.json").string(), 0, nullptr, nullptr, ""); };
  };
  expect_input_error(task_with("../../../../escaped", 1), "has the name '../../../../escaped'");
  expect_input_error(task_with("..", 1), "has the name '..'");
  expect_input_error(task_with("a/b", 1), "has the name 'a/b'");
  expect_input_error(task_with("", 1), "has the name ''");
  expect_input_error(task_with("ok", -5), "has the seed -5: a seed is a whole number in [0, 2147483647]");
  expect_input_error(task_with("ok", 1180591620717411303424.0), "has the seed ");
  expect_input_error(task_with("ok", 2147483648LL), "has the seed 2147483648");
  expect_input_error(task_with("ok", 1.5), "has the seed 1.5");
  EXPECT_FALSE(fs::exists(root / "runs"));
  EXPECT_FALSE(fs::exists(root.parent_path().parent_path() / "escaped"));
  EXPECT_FALSE(fs::exists(sub / "status" / "0"));
  // a good one runs
  EXPECT_EQ(task_with("ok", 3)(), 0);
  EXPECT_TRUE(fs::exists(root / "runs/ok/seed3/sim/summary.json"));
  fs::remove_all(root);
}

// a grid's size is known before any cell is made: a large one runs only when asked for
TEST(Sweep, ALargeGridIsRefusedUnlessAskedFor) {
  SweepSpec s;
  for (const char* k : {"learner.alpha", "learner.beta", "learner.gamma", "learner.lambda", "learner.tau", "learner.u_max_m"}) {
    add_sweep_set(s, std::string(k) + "=1,2,3,4,5,6,7,8,9,10");
  }
  EXPECT_EQ(sweep_size(s), 1000000u);
  expect_input_error([&] { check_sweep_size(s, 1000); },
                     "sweep: the grid has 1000000 cells, more than --max-cells 1000: pass --yes");
  check_sweep_size(s, 0);
  check_sweep_size(s, 1000000);
  const auto dir = fresh_dir("sweep-large");
  SweepOptions o;
  o.out_dir = dir.string();
  o.max_cells = 1000;
  expect_input_error([&] { run_sweep(s, o); }, "the grid has 1000000 cells");
  EXPECT_FALSE(fs::exists(dir));
  SweepSpec huge;
  for (int i = 0; i < 12; ++i) add_sweep_set(huge, fmt::format("k{}=1,2,3,4,5,6,7,8,9,10", i));
  expect_input_error([&] { check_sweep_size(huge, 0); }, "more than one sweep runs (10000000)");
  expect_input_error([&] { sweep_cells(huge); }, "more than one sweep runs");
  EXPECT_EQ(sweep_size(SweepSpec{}), 1u);
}

// the seed is the runner's, and a swept key is not also set for every cell
TEST(Sweep, TheSeedIsNotSweptAndASweptKeyIsNotAlsoSet) {
  SweepSpec seed;
  add_sweep_set(seed, "run.seed=1,2");
  expect_input_error([&] { sweep_cells(seed); }, "sets run.seed, which every cell runs over: seeds are --seeds");
  SweepSpec set_seed;
  add_sweep_set(set_seed, "run.seed=3");
  expect_input_error([&] { sweep_cells(set_seed); }, "the setting 'run.seed=3' sets run.seed");
  SweepSpec cell_seed;
  cell_seed.cells.push_back({"c", {"run.seed=4"}});
  expect_input_error([&] { sweep_cells(cell_seed); }, "cell 'c' sets run.seed");
  SweepSpec both;
  add_sweep_set(both, "learner.gamma=0.9,0.99");
  add_sweep_set(both, "learner.gamma=0.95");
  expect_input_error([&] { sweep_cells(both); },
                     "learner.gamma is swept and also set for every cell ('learner.gamma=0.95')");
  SweepSpec fine;
  add_sweep_set(fine, "learner.gamma=0.9,0.99");
  add_sweep_set(fine, "learner.alpha=0.5");
  EXPECT_EQ(sweep_cells(fine).size(), 2u);
}

}  // namespace
}  // namespace vrl::experiment
