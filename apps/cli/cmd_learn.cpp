// vrl learn: one learning run on one environment.

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "view_flags.h"
#include "progress.h"
#include "vrl/core/check.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/plugin/hardware_plugin.h"
#include "vrl/viewer/run_view.h"

namespace vrl::cli {
namespace {

struct LearnArgs {
  std::string env;
  std::string learner;
  std::int64_t seed = -1;
  std::string config;
  std::vector<std::string> sets;
  std::string out;
  int max_trials = 0;
  std::string init;
  bool quiet = false;
  bool force = false;
  bool record_io = false;
  std::string hardware_plugin;
  viewer::ViewFlags view;
};

int run_learn(const LearnArgs& a) {
  viewer::check_view_flags(a.view);  // before anything is built
  std::vector<std::string> overrides = a.sets;
  if (!a.env.empty()) overrides.push_back("run.env=\"" + a.env + "\"");
  if (!a.learner.empty()) overrides.push_back("run.learner=\"" + a.learner + "\"");
  // -1 and 0 mean "not given": the options' checks refuse them as values
  if (a.seed >= 0) overrides.push_back("run.seed=" + std::to_string(a.seed));
  if (a.max_trials > 0) overrides.push_back("run.max_trials=" + std::to_string(a.max_trials));
  // the lab's library, loaded before the config (it declares the [plugin] settings) and the
  // environment it builds, and unloaded after it (the environment holds the library: a driver
  // thread given up in its code keeps both)
  std::shared_ptr<plugin::HardwarePlugin> hardware;
  if (!a.hardware_plugin.empty()) hardware = std::make_shared<plugin::HardwarePlugin>(a.hardware_plugin);
  const auto config = experiment::load_config(a.config, overrides,
                                              hardware ? hardware->settings() : std::vector<experiment::PluginSetting>{});
  std::shared_ptr<envs::Env> env;
  if (hardware) {
    env = plugin::shared_env(hardware, config);
  } else {
    env = experiment::make_env(config);
  }
  if (a.force && !a.init.empty()) {
    // --force empties --out before the run reads its initial model
    const auto init = std::filesystem::weakly_canonical(a.init).parent_path();
    if (init == std::filesystem::weakly_canonical(a.out)) {
      throw core::InputError(fmt::format("--init '{}' is in --out '{}', which --force would empty first; "
                                         "copy the model elsewhere or choose another --out", a.init, a.out));
    }
  }
  // before the recorder or the run writes anything into it: one run per folder
  const auto out_lock = experiment::claim_run_dir(a.out, a.force);  // held for the run
  if (!a.init.empty()) {
    if (const auto w = init_model_warning(a.init); !w.empty()) std::fprintf(stderr, "vrl: warning: %s\n", w.c_str());
  }
  // quiet, it still says what a pending stop waits for
  ProgressLine progress(fmt::format("[{} seed {}] ", experiment::to_string(config.run.env), config.run.seed),
                        config.run.max_trials, a.quiet);
  experiment::RunOptions opt;
  opt.out_dir = a.out;
  opt.init_model = a.init;
  opt.observer = &progress;
  opt.stop = &g_stop;
  opt.stop_now = &g_stop_now;
  opt.command_line = g_command_line;
  opt.record_io = a.record_io;
  if (hardware) opt.summary_extra["hardware_plugin"] = hardware->provenance();
  // the live view and recording, built only when asked for
  viewer::RunView view(a.view, config, a.out, env->control_dt_s(), opt);
  const auto s = experiment::run_learning(config, std::move(env), opt);
  progress.finish();
  if (!s.aborted.empty()) {
    std::fprintf(stderr, "vrl: error: the run was aborted after trial %d: %s (the files in %s are complete)\n",
                 s.trials, s.aborted.c_str(), a.out.c_str());
    return 3;
  }
  std::printf("%s after %d trials (first success: %s), %d units, %.1f s; results in %s\n",
              s.reached ? "stop rule met" : (s.interrupted ? "interrupted" : "trial cap reached"),
              s.trials, s.first_success ? std::to_string(s.first_success).c_str() : "none",
              s.units_critic, s.wall_s, a.out.c_str());
  return s.interrupted ? 130 : 0;
}

}  // namespace

void add_learn_command(CLI::App& app, std::vector<Command>& out) {
  auto args = std::make_shared<LearnArgs>();
  auto* cmd = app.add_subcommand("learn", "learn on one environment until the stop rule or the trial cap");
  cmd->add_option("--env", args->env, "sim | virtual | real (default: the config's run.env)");
  cmd->add_option("--learner", args->learner, "which learner learns (default: the config's run.learner; --list-learners)");
  // before --out is checked: a listing needs no run
  cmd->add_flag_callback(
         "--list-learners",
         [] {
           for (const auto& l : learning::learners()) std::printf("%s\n", std::string(l.name).c_str());
           std::fflush(stdout);
           throw CLI::Success();
         },
         "print the learners' names, one a line, and exit")
      ->trigger_on_parse();
  add_seed_option(cmd, args->seed, "random seed (default: the config's run.seed)");
  cmd->add_option("--config", args->config, "TOML config file (default: built-in paper settings)")
      ->check(input_file("config file"));
  cmd->add_option("--set", args->sets, "override one setting, key=value (repeatable)");
  cmd->add_option("--out", args->out, "output folder")->required();
  add_max_trials_option(cmd, args->max_trials, "trial cap");
  cmd->add_option("--init", args->init, "continue from this model file (a run folder's model.vrlm)");
  cmd->add_flag("--quiet", args->quiet, "no progress line");
  cmd->add_flag("--force", args->force,
                "replace the run in a non-empty --out: removes the files a run writes there first, "
                "and refuses, removing nothing, if the folder holds any other file");
  add_view_flags(cmd, args->view, "", "serve a live view of the run (prints 'view: URL')",
                 "with --view, times real time (default 1; 0: unpaced)");
  cmd->add_flag("--record-io", args->record_io,
                "write io.vrlrec: every measurement the learner gets and every command it gives, with "
                "times, for vrl replay");
  cmd->add_option("--hardware-plugin", args->hardware_plugin,
                  "run the stage on the environment this shared library builds (a lab's own arm, device "
                  "or tracker; docs/hardware.md section 3b)")
      ->check(input_file("hardware plugin", true));
  cmd->add_flag("--record", args->view.record, "write replay.csv and replay_trials.csv for vrl view");
  cmd->add_option("--record-every", args->view.record_every, "with --record, keep the motion of every k-th trial (default 10)");
  out.push_back({cmd, [args] { return run_learn(*args); }});
}

}  // namespace vrl::cli
