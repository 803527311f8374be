#pragma once
// An optional recording of a run for `vrl view`: the pendulum's motion in some trials and the
// learner's exploration and TD error per trial, written into the run folder as the run goes.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vrl/core/files.h"
#include "vrl/envs/env.h"
#include "vrl/experiment/learn.h"
#include "vrl/viewer/observers.h"

namespace vrl::viewer {

/// What a recording keeps. The defaults bound replay.csv to about 12 MB.
struct RecordOptions {
  int every = 10;            ///< record trial 1 and every `every`-th trial
  double seconds = 10.0;     ///< the first seconds of each recorded trial
  int max_recorded = 500;    ///< trials recorded at most; later ones are not
};

/// Writes, in out_dir, replay.csv (trial,t_s,x_command_m,x_measured_m,theta_deg: the first
/// `seconds` of the recorded trials) and replay_trials.csv (trial,decisions,mean_sigma,
/// mean_abs_td_error,mean_value: one row per trial). Samples go to a buffer sized once; files
/// are written between trials, a trial's rows whole or not at all (core::RowFile). Feed it
/// from the run's thread. Throws core::InputError naming the file and the reason when a file
/// cannot be written; both then hold complete rows only.
class Recorder final : public experiment::RunObserver, public envs::ControlObserver {
 public:
  Recorder(std::string out_dir, double control_dt_s, RecordOptions options = {});

  void on_control_step(const envs::ControlSample& s) override;
  void on_decision(int trial, const envs::Observation& obs, const learning::Decision& d) override;
  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override;

  /// Trials whose motion was recorded so far.
  int recorded() const { return recorded_; }

 private:
  bool wanted(int trial) const;
  void open();

  std::string dir_;
  RecordOptions opt_;
  std::vector<envs::ControlSample> buf_;
  std::unique_ptr<core::RowFile> replay_, stats_;
  int trial_ = 0;
  bool recording_ = false;
  int recorded_ = 0;
  DecisionMeans means_;
};

}  // namespace vrl::viewer
