#pragma once
// `vrl view DIR`: a finished (or running) run's folder read back and served as the same page
// as the live view, with a scrubber over its trials.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vrl/viewer/live_view.h"

namespace vrl::viewer {

/// One control period of a recorded trial, as in trace.csv and replay.csv.
struct ReplaySample {
  double t_s = 0.0;
  double x_command_m = 0.0;
  double x_measured_m = 0.0;
  double theta_deg = 0.0;
};

/// One row of trials.csv, with replay_trials.csv's columns when the run was recorded.
struct ReplayTrial {
  int trial = 0;
  int steps = 0;
  double hold_s = 0.0;
  int units_critic = 0;
  int units_actor = 0;
  bool success = false;
  bool has_stats = false;  ///< the three means below were recorded
  double mean_sigma = 0.0;
  double mean_abs_td = 0.0;
  double mean_value = 0.0;
};

/// A run folder as read from disk.
struct RunFolder {
  std::string dir;
  std::vector<ReplayTrial> trials;             ///< trials.csv
  nlohmann::json summary;                      ///< summary.json, null when absent
  std::string config_toml;                     ///< config.toml, empty when absent
  std::map<int, std::vector<ReplaySample>> motion;  ///< replay.csv by trial, plus trace.csv as the last trial
};

/// Reads a run folder. Throws core::InputError when DIR is not a folder, has no trials.csv,
/// or a file in it is malformed (naming the file and line).
RunFolder load_run(const std::string& dir);

/// The page for one run folder, served until destroyed. Throws core::InputError like LiveView.
class ReplayView {
 public:
  ReplayView(RunFolder run, ViewOptions options);
  ~ReplayView();
  ReplayView(const ReplayView&) = delete;
  ReplayView& operator=(const ReplayView&) = delete;

  std::string url() const;
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vrl::viewer
