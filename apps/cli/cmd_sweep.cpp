// vrl sweep: a grid of settings x seeds x a chain of stages, with a table and a figure.

#include <fmt/format.h>

#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "engine_flags.h"
#include "progress.h"
#include "vrl/core/check.h"
#include "vrl/experiment/sweep.h"

namespace vrl::cli {
namespace {

struct SweepArgs {
  std::string config;
  std::string file;
  std::vector<std::string> sets;
  std::string env;
  std::string chain;
  std::string out = "runs/sweep";
  int seeds = 5;
  int first_seed = 1;
  int jobs = 0;
  int max_trials = 0;
  bool quiet = false;
  bool resume = false;
  bool force = false;
  bool yes = false;
  std::int64_t max_cells = 1000;
  EngineFlags engine;
};

int run_sweep_command(const SweepArgs& a) {
  experiment::SweepSpec spec;
  if (!a.file.empty()) experiment::read_sweep_file(a.file, spec);
  for (const auto& s : a.sets) experiment::add_sweep_set(spec, s);
  if (a.max_trials > 0) spec.sets.push_back("run.max_trials=" + std::to_string(a.max_trials));
  experiment::SweepOptions opt;
  opt.out_dir = a.out;
  opt.config_path = a.config;
  // parsed once here; --env's names are checked by its option
  if (!a.chain.empty()) {
    opt.stages = experiment::parse_chain(a.chain);
  } else if (!a.env.empty()) {
    from_string(a.env, opt.stages.front());
  }
  opt.seeds = a.seeds;
  opt.first_seed = a.first_seed;
  opt.resume = a.resume;
  opt.force = a.force;
  // the grid's size before anything is made of it: a large one only when asked for
  const auto n_cells = experiment::sweep_size(spec);
  std::printf("sweep: %llu cells x %d seeds x %zu stages\n", static_cast<unsigned long long>(n_cells), a.seeds,
              opt.stages.size());
  std::fflush(stdout);
  opt.max_cells = a.yes ? 0 : static_cast<std::uint64_t>(a.max_cells);
  experiment::check_sweep_size(spec, opt.max_cells);
  const auto cells = experiment::sweep_cells(spec);
  StudyProgress progress(static_cast<int>(cells.size() * opt.stages.size()) * a.seeds, a.quiet,
                         "sweep");
  auto& ro = opt.runner;
  ro.jobs = a.jobs;
  ro.stop = &g_stop;
  ro.stop_now = &g_stop_now;
  ro.command_line = g_command_line;
  apply_engine_flags(a.engine, ro.engine, ro.slurm);
  ro.observer_for = [&](const std::string& c, int s, experiment::EnvKind st) {
    return progress.observer_for(c, s, st);
  };
  ro.on_stage_end = [&](const experiment::StageResult& r) { progress.stage_end(r); };
  ro.on_plan = [&](const std::vector<experiment::Chain>& chains, int workers) { progress.plan(chains, workers); };
  ro.on_message = [&](const std::string& m) { progress.message(m); };
  nlohmann::json table;
  try {
    table = experiment::run_sweep(spec, opt);
  } catch (const core::InputError& e) {
    if (!g_stop.load()) throw;
    progress.finish();
    std::fprintf(stderr, "vrl: %s\n", e.what());
    return 130;
  }
  progress.finish();
  if (progress.resumed_count() > 0) {
    std::printf("%d stages were finished in an earlier run and reused (--resume)\n",
                progress.resumed_count());
  }
  std::printf("trials per cell (median, range over %d seeds; last stage %s)\n", a.seeds,
              std::string(experiment::to_string(opt.stages.back())).c_str());
  for (const auto& c : table["cells"]) {
    const auto& st = c["stages"].back();
    std::printf("  %-40s median %s  range %s to %s  (%d of %d met the stop rule)\n",
                c["name"].get<std::string>().c_str(), experiment::count_text(st["median"]).c_str(),
                experiment::count_text(st["min"]).c_str(), experiment::count_text(st["max"]).c_str(),
                st["n_reached"].get<int>(),
                a.seeds);
  }
  std::printf("summary: %s/index.md\n", a.out.c_str());
  return 0;
}

}  // namespace

void add_sweep_command(CLI::App& app, std::vector<Command>& out) {
  auto a = std::make_shared<SweepArgs>();
  auto* cmd = app.add_subcommand("sweep",
                                 "a grid of settings x seeds x a chain of stages: trials per cell "
                                 "(sweep.csv, .json, .md), a figure, index.md");
  cmd->add_option(
      "--set", a->sets,
      "key=value for every cell, or key=v1,v2,... to sweep the key over the values (repeatable; "
      "every combination of the swept keys is a cell)");
  cmd->add_option(
         "--sweep", a->file,
         "a sweep file (TOML): set = [\"key=value\", ...], a [grid] table of key = [values], "
         "[[cell]] tables with name and set")
      ->check(input_file("sweep file"));
  cmd->add_option("--config", a->config, "TOML config file every cell starts from")
      ->check(input_file("config file"));
  auto* env = cmd->add_option("--env", a->env, "the environment each cell learns on (default sim)")
                  ->check(CLI::IsMember({"sim", "virtual", "real"}));
  cmd->add_option(
         "--chain", a->chain,
         "stages in order, each continuing from the last model, e.g. sim,real (instead of --env)")
      ->check(non_empty("name the stages, e.g. sim,real"))
      ->excludes(env);
  add_seed_range_options(cmd, a->seeds, a->first_seed, "seeds per cell (default 5)");
  cmd->add_option("--out", a->out, "output folder (default runs/sweep)");
  add_jobs_option(cmd, a->jobs);
  add_max_trials_option(cmd, a->max_trials, "trial cap per stage (run.max_trials)");
  cmd->add_option("--max-cells", a->max_cells, "refuse a grid of more cells than this (default 1000)")
      ->check(integer_in(1, static_cast<std::int64_t>(experiment::kMaxSweepCells)));
  cmd->add_flag("--yes", a->yes, "run a grid of any size (up to 10^7 cells), past --max-cells");
  cmd->add_flag("--quiet", a->quiet, "no progress line");
  cmd->add_flag("--resume", a->resume,
                "reuse every stage whose folder under --out holds a finished run of the same "
                "settings (after a "
                "crash, Ctrl-C, or on the other engine; or to add seeds or cells)");
  cmd->add_flag("--force", a->force,
                "replace the sweep in a non-empty --out: removes the files a sweep writes there "
                "first, and refuses, "
                "removing nothing, if the folder holds any other file")
      ->excludes("--resume");
  add_engine_flags(cmd, a->engine);
  out.push_back({cmd, [a] { return run_sweep_command(*a); }});
}

void add_task_command(CLI::App& app, std::vector<Command>& out) {
  struct Args {
    std::string plan;
    int index = -1;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "task", "run one chain of a study's or sweep's Slurm plan (what each array task runs)");
  cmd->add_option("--plan", a->plan, "the plan file --engine slurm wrote (OUT/slurm/N/plan.json)")
      ->required()
      ->check(input_file("plan file", true));
  cmd->add_option("--index", a->index, "the chain's index in the plan ($SLURM_ARRAY_TASK_ID)")
      ->required()
      ->check(integer_in(0, std::numeric_limits<int>::max()));
  out.push_back({cmd, [a] {
                   return experiment::run_plan_task(a->plan, a->index, &g_stop, &g_stop_now,
                                                    g_command_line);
                 }});
}

}  // namespace vrl::cli
