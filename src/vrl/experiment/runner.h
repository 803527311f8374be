#pragma once
// The one runner behind `vrl study` and `vrl sweep`: chains of learning stages, one per setting
// and seed, run by an engine — worker threads in this process, or a Slurm job array whose tasks
// run `vrl task` on the cluster's nodes into the same folder. Both engines write the same files,
// so a study started on one continues on the other with --resume.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "vrl/envs/env.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"

namespace vrl::experiment {

/// One chain for one seed: the stages run in order, each continuing from the last model, in
/// root/runs/NAME/seedN/STAGE.
struct Chain {
  std::string name;                 ///< a condition of Table 1 or a sweep's cell
  Config config;                    ///< every stage's settings but run.env and run.seed
  std::vector<EnvKind> stages;      ///< the environment of each stage
  int seed = 0;
};

/// One stage's result, as the tables need it.
struct StageResult {
  std::string condition;  ///< the chain's name
  EnvKind stage = EnvKind::kSim;
  std::string dir;
  int seed = 0;
  RunSummary summary;
  bool resumed = false;  ///< taken from a finished run in its folder (RunnerOptions::resume)
};

enum class Engine { local, slurm };

/// "local" or "slurm"; throws core::InputError naming the value otherwise.
Engine parse_engine(const std::string& name);

/// How --engine slurm submits and watches its job array.
struct SlurmOptions {
  std::string sbatch = "sbatch";  ///< programs, looked up on PATH
  std::string squeue = "squeue";
  std::string scancel = "scancel";
  std::vector<std::string>
      sbatch_args;          ///< given to sbatch as they are (--partition=..., --time=...)
  std::string vrl_program;  ///< the vrl each task runs; empty = this process's own binary
  double poll_s = 2.0;      ///< how often the folder and squeue are looked at
};

struct RunnerOptions {
  std::string out_dir;
  Engine engine = Engine::local;
  int jobs = 0;  ///< local: parallel chains; 0 = the CPUs this process may use (core::usable_cpus)
  SlurmOptions slurm;
  const std::atomic<bool>* stop = nullptr;
  const std::atomic<bool>* stop_now = nullptr;  ///< RunOptions::stop_now for every stage
  /// Reuse a stage whose folder already holds a finished run of the same resolved config and
  /// initial model. Once a stage of a chain runs, the later stages run too.
  bool resume = false;
  std::string command_line;  ///< recorded in every stage's summary.json
  // Hooks, each may be empty; called from the thread that runs the stage (local) or the
  // waiting thread (slurm), outside the step loop. Chains run in parallel.
  std::function<RunObserver*(const std::string& chain, int seed, EnvKind stage)> observer_for;
  std::function<envs::ControlObserver*(const std::string& chain, int seed, EnvKind stage)>
      control_observer_for;
  /// Builds a stage's environment in place of make_env (a lab's hardware plugin), or returns
  /// null for a stage it does not build, which then runs on vrl's own; what it puts in
  /// `summary_extra` goes into the stage's summary.json. Local engine only.
  std::function<std::shared_ptr<envs::Env>(const Config&, nlohmann::json& summary_extra)> make_env;
  /// A stage has ended (run, or taken from its folder).
  std::function<void(const StageResult&)> on_stage_end;
  /// Local engine: the chains in the order they start (the longest first, longest_first in
  /// schedule.h) and how many run at once, before the first one starts (for an ETA).
  std::function<void(const std::vector<Chain>&, int workers)> on_plan;
  /// A line for the user (slurm: the job's id, failed tasks).
  std::function<void(const std::string&)> on_message;
};

struct RunnerResult {
  /// Every stage of every chain, sorted by (chain, seed, stage name).
  std::vector<StageResult> results;
  int workers = 0;                   ///< local: threads; slurm: array tasks submitted
  std::string engine;
};

/// Runs every chain. A stage that was aborted (RunSummary::aborted: a safety stop, a fault of
/// the hardware) ends its chain: no later stage starts from its model, and the result lists it
/// with its reason. Throws core::InputError when a stage fails (naming its chain and seed;
/// with slurm, every failed task and its log), when stopped (finished stages are kept for
/// --resume), or for bad options.
RunnerResult run_chains(const std::vector<Chain>& chains, const RunnerOptions& options);

/// The median of the seeds' figures, as the tables give it (the mean of the middle two for an
/// even count). `values` must not be empty.
double median(std::vector<double> values);

/// A count of trials (a median, a minimum) as a table shows it: "1722" for a whole number
/// (not JSON's "1722.0"), "1708.5" for a median between two, "-" for none (null).
std::string count_text(const nlohmann::json& value);

/// The stage's folder under a study or sweep's root.
std::string stage_dir(const std::string& root, const std::string& chain, int seed, EnvKind stage);

/// Whether `rel` (under a study or sweep root) is a file or folder the runner writes for chains
/// named one of `names`: `runs/NAME/seedN/STAGE/<run files>` and `slurm/<submission>/...`
bool is_runner_file(const std::filesystem::path& rel, bool is_folder,
                    const std::vector<std::string>& names);

/// What a Slurm task runs (`vrl task --plan FILE --index I`): chain I of the plan that
/// --engine slurm wrote, resumed from its folder, then its exit status into the plan's
/// status folder. Returns the exit status.
int run_plan_task(const std::string& plan_path, int index, const std::atomic<bool>* stop,
                  const std::atomic<bool>* stop_now, const std::string& command_line);

}  // namespace vrl::experiment
