// The vrl command: learning runs, the paper's study, nodes, the live view.

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include "progress.h"
#include "vrl/core/check.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"

namespace {

std::atomic<bool> g_stop{false};

void on_signal(int) { g_stop.store(true); }

struct LearnArgs {
  std::string env;
  std::int64_t seed = -1;
  std::string config;
  std::vector<std::string> sets;
  std::string out;
  int max_trials = 0;
  std::string init;
  bool quiet = false;
};

int run_learn(const LearnArgs& a) {
  std::vector<std::string> overrides = a.sets;
  if (!a.env.empty()) overrides.push_back("run.env=\"" + a.env + "\"");
  if (a.seed >= 0) overrides.push_back("run.seed=" + std::to_string(a.seed));
  if (a.max_trials > 0) overrides.push_back("run.max_trials=" + std::to_string(a.max_trials));
  const auto config = vrl::experiment::load_config(a.config, overrides);
  auto env = vrl::experiment::make_env(config);
  vrl::cli::ProgressLine progress(fmt::format("[{} seed {}] ", config.run.env, config.run.seed),
                                  config.run.max_trials);
  vrl::experiment::RunOptions opt;
  opt.out_dir = a.out;
  opt.init_model = a.init;
  opt.observer = a.quiet ? nullptr : &progress;
  opt.stop = &g_stop;
  const auto s = vrl::experiment::run_learning(config, *env, opt);
  progress.finish();
  std::printf("%s after %d trials (first success: %s), %d units, %.1f s; results in %s\n",
              s.reached ? "stop rule met" : (s.interrupted ? "interrupted" : "trial cap reached"),
              s.trials, s.first_success ? std::to_string(s.first_success).c_str() : "none",
              s.units_critic, s.wall_s, a.out.c_str());
  return s.interrupted ? 130 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vrl: robot task learning by reinforcement learning in virtual space"};
  app.require_subcommand(1);

  LearnArgs learn;
  auto* cmd = app.add_subcommand("learn", "learn on one environment until the stop rule or the trial cap");
  cmd->add_option("--env", learn.env, "sim | virtual | real (default: the config's run.env)");
  cmd->add_option("--seed", learn.seed, "random seed (default: the config's run.seed)");
  cmd->add_option("--config", learn.config, "TOML config file (default: built-in paper settings)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", learn.sets, "override one setting, key=value (repeatable)");
  cmd->add_option("--out", learn.out, "output folder")->required();
  cmd->add_option("--max-trials", learn.max_trials, "trial cap");
  cmd->add_option("--init", learn.init, "continue from this model file (a run folder's model.vrlm)");
  cmd->add_flag("--quiet", learn.quiet, "no progress line");

  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (cmd->parsed()) return run_learn(learn);
  } catch (const vrl::core::InputError& e) {
    std::fprintf(stderr, "vrl: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
