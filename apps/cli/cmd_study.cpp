// vrl study table1: the paper's Table 1, every condition and seed, with figures and a summary.

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "commands.h"
#include "engine_flags.h"
#include "progress.h"
#include "view_flags.h"
#include "vrl/core/check.h"
#include "vrl/experiment/study.h"
#include "vrl/plugin/hardware_plugin.h"
#include "vrl/viewer/study_view.h"

namespace vrl::cli {
namespace {

struct StudyArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string learner;
  std::string out = "runs/table1";
  int seeds = 5;
  int first_seed = 1;
  int jobs = 0;
  int max_trials = 0;
  bool quiet = false;
  bool resume = false;
  bool force = false;
  std::string hardware_plugin;
  EngineFlags engine;
  viewer::ViewFlags view = [] {
    viewer::ViewFlags f;
    f.speed = 0.0;  // a study is unpaced while viewed unless asked: paced, an hour becomes days
    return f;
  }();
};

int run_study(const StudyArgs& a) {
  std::vector<std::string> overrides = a.sets;
  if (!a.learner.empty()) overrides.push_back("run.learner=\"" + a.learner + "\"");
  if (a.max_trials > 0) overrides.push_back("run.max_trials=" + std::to_string(a.max_trials));
  // the lab's library first: it declares the [plugin] settings; it outlives every environment it built
  std::shared_ptr<plugin::HardwarePlugin> hardware;
  if (!a.hardware_plugin.empty()) {
    if (a.jobs > 1) {
      throw core::InputError(fmt::format("--hardware-plugin runs the chains one at a time (one set of hardware): "
                                         "--jobs {} cannot apply",
                                         a.jobs));
    }
    hardware = std::make_shared<plugin::HardwarePlugin>(a.hardware_plugin);
  }
  const auto base = experiment::load_config(a.config, overrides,
                                            hardware ? hardware->settings() : std::vector<experiment::PluginSetting>{});
  StudyProgress progress(a.seeds * 5, a.quiet);
  experiment::StudyOptions opt;
  opt.out_dir = a.out;
  opt.seeds = a.seeds;
  opt.first_seed = a.first_seed;
  opt.jobs = a.jobs;
  opt.stop = &g_stop;
  opt.stop_now = &g_stop_now;
  opt.resume = a.resume;
  opt.force = a.force;
  opt.command_line = g_command_line;
  apply_engine_flags(a.engine, opt.engine, opt.slurm);
  // the lab's library builds the stages it can
  if (hardware) {
    opt.jobs = 1;
    opt.hardware_plugin = hardware->provenance();
    opt.make_env = [hardware](const experiment::Config& c, nlohmann::json& extra) {
      auto env = plugin::shared_env_or_null(hardware, c);
      if (env != nullptr) extra["hardware_plugin"] = hardware->provenance();
      return env;
    };
  }
  opt.on_message = [&](const std::string& m) { progress.message(m); };
  // quiet, the observers still say what a pending stop waits for
  opt.observer_for = [&](const std::string& c, int s, experiment::EnvKind st) {
    return progress.observer_for(c, s, st);
  };
  opt.on_stage_end = [&](const experiment::StageResult& r) { progress.stage_end(r); };
  opt.on_plan = [&](const std::vector<experiment::Chain>& chains, int workers) { progress.plan(chains, workers); };
  // the live view, built only with --view, after the progress line so both get every event
  viewer::StudyView view(a.view, base, opt);
  nlohmann::json table;
  try {
    table = experiment::run_table1(base, opt);
  } catch (const core::InputError& e) {
    if (!g_stop.load()) throw;
    // Ctrl-C: the stages ended after their current trial, as vrl learn's run does
    progress.finish();
    std::fprintf(stderr, "vrl: %s\n", e.what());
    return 130;
  }
  progress.finish();
  if (progress.resumed_count() > 0) {
    std::printf("%d stages were finished in an earlier run and reused (--resume)\n", progress.resumed_count());
  }
  std::printf("Table 1: trials on the real task (median, range; paper)\n");
  int aborted = 0;
  for (const auto& row : table["conditions"]) {
    std::printf("%s\n", table_row_text(row).c_str());
    aborted += static_cast<int>(row["aborted"].size());
  }
  std::printf("summary: %s/index.md\n", a.out.c_str());
  if (aborted > 0) {
    std::fprintf(stderr, "vrl: error: %d stage%s aborted (see above; their chains did not go on); the files in %s "
                         "are complete\n", aborted, aborted == 1 ? " was" : "s were", a.out.c_str());
    return 3;
  }
  return 0;
}

}  // namespace

void add_study_command(CLI::App& app, std::vector<Command>& out) {
  auto a = std::make_shared<StudyArgs>();
  auto* study = app.add_subcommand("study", "run one of the paper's studies");
  study->require_subcommand(1);
  auto* t1 = study->add_subcommand("table1", "Table 1: real only, sim then real, virtual then real");
  add_seed_range_options(t1, a->seeds, a->first_seed, "number of seeds (default 5; the paper ran 3)");
  t1->add_option("--out", a->out, "output folder (default runs/table1)");
  t1->add_option("--config", a->config, "TOML config file")->check(input_file("config file"));
  t1->add_option("--set", a->sets, "override one setting, key=value (repeatable)");
  t1->add_option("--learner", a->learner, "which learner learns every stage (default: the config's run.learner; vrl learn --list-learners)");
  add_jobs_option(t1, a->jobs);
  add_max_trials_option(t1, a->max_trials, "trial cap per stage");
  t1->add_flag("--quiet", a->quiet, "no progress line");
  t1->add_flag("--resume", a->resume,
               "reuse every stage whose folder under --out holds a finished run of the same settings "
               "and initial model (after a crash or Ctrl-C, or to add seeds to a finished study); "
               "an unfinished stage starts again from its first trial");
  t1->add_flag("--force", a->force,
               "replace the study in a non-empty --out: removes the files a study writes there first, "
               "and refuses, removing nothing, if the folder holds any other file")
      ->excludes("--resume");
  t1->add_option("--hardware-plugin", a->hardware_plugin,
                 "run the stages this shared library builds on it (a lab's own arm, device or tracker; "
                 "docs/hardware.md section 3b), the others on vrl's stand-ins; chains run one at a time")
      ->check(input_file("hardware plugin", true));
  add_engine_flags(t1, a->engine);
  add_view_flags(t1, a->view, "",
                 "serve a live view (prints 'view: URL'): a panel per condition, seed and stage, "
                 "a chain's stages side by side",
                 "with --view, hold every running stage to X times real time, for short demos "
                 "(default 0: unpaced, so the study takes as long as without the view; a chain "
                 "simulates 12-17 h, so 1x would take days; the page then samples each running "
                 "pendulum's newest state 50 times a second)");
  out.push_back({t1, [a] { return run_study(*a); }});
}

}  // namespace vrl::cli
