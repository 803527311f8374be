#pragma once
// vrl replay: a recorded run's learner run again on its record, with no world at all.

#include <filesystem>
#include <string>
#include <vector>

#include "vrl/experiment/learn.h"

namespace vrl::experiment {

/// What a replay did besides the run itself.
struct ReplayResult {
  RunSummary summary;
  int recorded_trials = 0;  ///< whole trials in the record
  std::string torn;         ///< why the record's end was dropped (a crash); empty if whole
  /// What the record's description says that a replay cannot vouch for: another vrl version
  /// wrote it, or its config hash is not its config's (an edited record).
  std::vector<std::string> warnings;
};

/// Runs the learner of `record` (a run's io.vrlrec) again from the config and initial model
/// the record holds, into options.out_dir (claimed by the caller), feeding it the recorded
/// measurements and checking that each command it gives is bit for bit the recorded one. The
/// run's files are then those of the recorded run: trials.csv, model.vrlm and trace.csv byte
/// for byte. options.initial, record_io, stop and stop_now are set here; a stop the user gives
/// is passed on as `user_stop` and `user_stop_now`. Throws core::InputError naming the record
/// for a malformed record and for a learner that does not do what the recorded one did.
ReplayResult replay_run(const std::filesystem::path& record, RunOptions options,
                        const std::atomic<bool>* user_stop = nullptr,
                        const std::atomic<bool>* user_stop_now = nullptr);

}  // namespace vrl::experiment
