#pragma once
// A learning run: trials on one environment until the stop rule or the trial cap, with every
// result written to the run's folder as it happens.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "vrl/core/files.h"
#include "vrl/envs/env.h"
#include "vrl/experiment/config.h"
#include "vrl/learning/actor_critic.h"

namespace vrl::experiment {

/// One row of trials.csv.
struct TrialRecord {
  int trial = 0;
  int steps = 0;        ///< control steps held
  double hold_s = 0.0;  ///< steps times the control period
  int units_critic = 0;
  int units_actor = 0;
  bool success = false;
  bool fault = false;  ///< void trial: a sensor or the arm became unusable
  std::int64_t late_periods = 0;  ///< control periods that began late (wall-clock plants)
};

/// What the run did, as written to summary.json.
struct RunSummary {
  bool reached = false;     ///< the stop rule was met
  bool interrupted = false; ///< stopped by the user before the end
  int trials = 0;
  int first_success = 0;    ///< 0 when no trial succeeded
  int units_critic = 0;
  int units_actor = 0;
  bool unit_cap_reached = false;
  std::int64_t steps = 0;   ///< control steps over all trials
  double best_hold_s = 0.0;
  int faults = 0;           ///< void trials
  std::int64_t late_periods = 0;  ///< control periods that began late (wall-clock plants)
  /// Why the run stopped early: persistent sensor faults, a safety stop, an exception from the
  /// environment. The hardware was e-stopped and the trial in progress is void.
  std::string aborted;
  double wall_s = 0.0;      ///< the one field that is not reproducible
  /// Also names the hash of c's config.toml ("config_hash"), so that the summary proves which
  /// config it belongs to; "trials" is the number of rows trials.csv must hold.
  nlohmann::json to_json(const Config& c, const nlohmann::json& init) const;
  /// The inverse of to_json for the summary's own fields. Throws nlohmann::json::exception
  /// when one is missing or of the wrong type.
  static RunSummary from_json(const nlohmann::json& j);
};

/// Called between trials and, for the live view, every decision. Must not block.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void on_trial(const TrialRecord& record, const RunSummary& so_far) = 0;
  virtual void on_decision(int /*trial*/, const envs::Observation& /*obs*/,
                           const learning::Decision& /*d*/) {}
  /// Called once when RunOptions::stop is seen in the middle of a trial, which then runs to its
  /// end: `wall_s_left` is the wall time it may still take at the pace so far (NaN before the
  /// first step).
  virtual void on_stop_pending(int /*trial*/, double /*wall_s_left*/) {}
};

/// A model to continue from, already read: what a record holds (vrl replay).
struct InitialModel {
  learning::LearnedModel model;
  nlohmann::json record;  ///< as summary.json and the model's provenance name it ("init_model")
};

/// The file a run with RunOptions::record_io writes into its folder.
inline constexpr const char* kIoRecordFile = "io.vrlrec";

struct RunOptions {
  std::string out_dir;            ///< where the run's files go; created if absent
  std::string init_model;         ///< model file to continue from; empty for a fresh learner
  /// Takes the place of init_model when set (a replay's initial model comes from its record).
  std::shared_ptr<const InitialModel> initial;
  /// Writes io.vrlrec: every measurement that enters the learner and every command that leaves
  /// it, with times, and the config and initial model, so that `vrl replay` can run the
  /// learner again on it (envs/io_record.h).
  bool record_io = false;
  /// Merged into summary.json (a replay says there what it replayed).
  nlohmann::json summary_extra = nlohmann::json::object();
  RunObserver* observer = nullptr;
  envs::ControlObserver* control_observer = nullptr;  ///< every control period (live view)
  const std::atomic<bool>* stop = nullptr;            ///< set asynchronously to end the run after this trial
  /// Set asynchronously (with `stop`) to end the run now: the trial in progress is void, so
  /// nothing of it is written or kept (trials.csv, model.vrlm and trace.csv are the last whole
  /// trial's) and every file is written whole.
  const std::atomic<bool>* stop_now = nullptr;
  /// The command that started the run, recorded in summary.json's provenance (may be empty).
  std::string command_line;
};

/// The hash that summary.json records of its run's config.toml text: "fnv1a64:" and 16 hex digits.
std::string config_hash(const std::string& toml_text);

/// core::write_file_atomically, which every run file is written with.
using core::write_file_atomically;

/// Makes `dir` ready for a new run's files, so that two runs never mix in one folder. A folder
/// that is absent or empty is used (and created). One that holds anything is refused, its
/// message ending in `hint` (what the user may do instead), unless `force`: then the entries
/// `ours(relative path, is_folder)` accepts are removed, folders only after what they hold. A
/// folder holding anything `ours` does not accept is refused with nothing removed, naming
/// those entries, since --force must never delete a user's files. Throws core::InputError.
/// The folder is held (hold_out_dir) before it is looked at and for as long as the returned
/// lock lives: keep it for the whole run, so that a second claim meanwhile is refused, naming
/// this process, instead of mixing its files in.
[[nodiscard]] core::FolderLock claim_out_dir(const std::filesystem::path& dir, bool force,
                   const std::function<bool(const std::filesystem::path&, bool)>& ours,
                   const std::string& hint);

/// Whether a learning run, `vrl up` or the live view's recorder writes `rel` into a run folder.
bool is_run_file(const std::filesystem::path& rel, bool is_folder);

/// The folder `dir`, created if absent, held by this process for as long as the lock lives
/// (core::lock_folder) without looking at what it holds: a --resume's. Throws core::InputError.
[[nodiscard]] core::FolderLock hold_out_dir(const std::filesystem::path& dir);

/// claim_out_dir for vrl learn's --out (and --force).
[[nodiscard]] core::FolderLock claim_run_dir(const std::string& dir, bool force);

/// The environment a config names. Throws core::InputError for one that cannot be built.
std::unique_ptr<envs::Env> make_env(const Config& c);

/// Runs the trials under the safety supervisor (docs/safety.md) and writes, in out_dir: config.toml (the resolved config), trials.csv
/// (one row per trial, flushed as it ends), model.vrlm (at checkpoints and the end),
/// trace.csv (the first trace_seconds of the last trial) and summary.json, last, once every
/// other file is complete; a summary of an earlier run in out_dir is removed before anything
/// else is written, so a folder with a summary always holds one finished run.
/// At every end the hardware is stopped first, once: deactivated at a normal end (the stop
/// rule, the cap, a stop after the trial), e-stopped on a fault (a safety stop, an exception
/// from the environment, a stop now, a failed write). An exception from the environment or a
/// safety stop ends the run as aborted (RunSummary::aborted names it) with every file whole:
/// the trial it cut short is void, the model is the last whole trial's, and a record replays to
/// there. Throws core::InputError if out_dir cannot be written (naming the file; every file
/// written stays whole: trials.csv keeps its complete rows) or the initial model is bad.
RunSummary run_learning(const Config& c, envs::Env& env, const RunOptions& options);

/// The same for an environment the run may own: one that needs_watchdog() (a lab's hardware)
/// runs on a driver thread under the watchdog (envs::WatchedEnv, safety.call_timeout_s); a hung
/// call then leaves `env` alive on the given-up thread. Check safety::abandoned_threads()
/// before the process ends.
RunSummary run_learning(const Config& c, std::shared_ptr<envs::Env> env, const RunOptions& options);

}  // namespace vrl::experiment
