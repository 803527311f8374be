#pragma once
// The paper's study (its Table 1): trials needed on the real task when learning there only,
// after a computer simulation with the ideal robot, and after learning in virtual space.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/experiment/runner.h"

namespace vrl::experiment {

/// One condition of Table 1: the stages run in order, each continuing from the last model.
struct Condition {
  std::string name;                 ///< real_only, sim_then_real, virtual_then_real
  std::vector<EnvKind> stages;      ///< environments, the last one is always kReal
  double paper_trials;              ///< the paper's Table 1 value
};

/// The three conditions of the paper's Table 1.
std::vector<Condition> table1_conditions();

struct StudyOptions {
  std::string out_dir;
  int seeds = 5;
  int first_seed = 1;
  int jobs = 0;  ///< local engine: parallel chains; 0 = the CPUs this process may use
  Engine engine = Engine::local;
  SlurmOptions slurm;                     ///< for Engine::slurm
  std::string command_line;               ///< recorded in table1.json, index.md and every summary.json
  std::function<void(const std::string&)> on_message;  ///< the engine's lines for the user
  const std::atomic<bool>* stop = nullptr;
  const std::atomic<bool>* stop_now = nullptr;  ///< RunOptions::stop_now for every stage
  /// Reuse a stage whose folder already holds a finished run (summary.json, not interrupted)
  /// of the same resolved config and the same initial model, instead of running it again.
  /// A study that crashed or was stopped then continues where it was, and a finished study
  /// grows by more seeds. Once a stage of a chain runs, the later stages run too.
  bool resume = false;
  /// Without resume, out_dir must be absent or empty (two studies never mix in one folder);
  /// with force, a folder that holds only a study's files is emptied first, and one holding
  /// anything else is refused untouched (claim_out_dir).
  bool force = false;
  // The hooks below may be empty. Each is called from the worker thread that runs the stage,
  // outside the step loop, so they may allocate; a stage's observers are then fed from that
  // thread only. Chains run in parallel, so hooks for different stages run at the same time.
  /// A stage's run observer (progress line, live view), asked for just before it starts.
  std::function<RunObserver*(const std::string& condition, int seed, EnvKind stage)> observer_for;
  /// A stage's control-period observer (the live view's pendulum, pacing), ditto.
  std::function<envs::ControlObserver*(const std::string& condition, int seed, EnvKind stage)>
      control_observer_for;
  /// Builds a stage's environment in place of make_env (a lab's hardware plugin), or returns
  /// null for a stage it does not build, which then runs on vrl's own; what it puts in
  /// `summary_extra` goes into the stage's summary.json. Local engine only.
  std::function<std::shared_ptr<envs::Env>(const Config&, nlohmann::json& summary_extra)> make_env;
  /// What ran the hardware (plugin::HardwarePlugin::provenance(): name, path, size, hash), for
  /// table1.json and index.md; null when vrl's own stand-ins did.
  nlohmann::json hardware_plugin;
  /// Called when a stage's run has returned (met the stop rule, reached the cap, interrupted),
  /// or, with resume, when a finished stage has been taken from its folder.
  std::function<void(const StageResult&)> on_stage_end;
  /// Local engine: the chains in the order they start and how many run at once (RunnerOptions).
  std::function<void(const std::vector<Chain>&, int workers)> on_plan;
};

/// Runs every condition for every seed (in parallel, one chain per worker), then writes
/// table1.{csv,md,json}, the learning curves and traces as CSV and (when gnuplot is present)
/// PNG and SVG, and index.md with the table, the figures and the settings.
/// Returns the table as written to table1.json. Throws core::InputError for bad options, an
/// output folder that holds files (see force), a stage that fails or a write that fails.
nlohmann::json run_table1(const Config& base, const StudyOptions& options);

/// Builds table1.json from finished stage results (exposed for tests).
nlohmann::json make_table1(const std::vector<StageResult>& results, const Config& base, int seeds);

}  // namespace vrl::experiment
