#pragma once
// Progress of runs on one updating terminal line that fits the terminal's width (or plain
// lines when stderr is not a terminal), and the results as the user reads them.

#include <chrono>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vrl/experiment/learn.h"
#include "vrl/experiment/schedule.h"
#include "vrl/experiment/study.h"

namespace vrl::cli {

/// Columns of the terminal on `fd` (TIOCGWINSZ), else $COLUMNS, else 80.
int terminal_columns(int fd);

/// Joins `parts` with " | ", dropping parts from the end (the first one is kept) until the
/// text fits in `width` - 1 columns (the last column makes some terminals wrap), then cuts it.
std::string fit_line(const std::vector<std::string>& parts, int width);

/// One run's progress: a line redrawn at 10 Hz on a terminal, one every 10 s in a log. Also
/// says, when a stop is pending, how long the trial may still take.
class ProgressLine final : public experiment::RunObserver {
 public:
  /// `quiet`: no progress, only the stop message.
  ProgressLine(std::string label, int max_trials, bool quiet = false);
  ~ProgressLine() override;
  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override;
  void on_stop_pending(int trial, double wall_s_left) override;
  void finish();

 private:
  std::string label_;
  int max_trials_;
  bool quiet_;
  bool tty_;
  bool open_ = false;
  std::chrono::steady_clock::time_point last_;
};

/// The study's line for all parallel stages: k of n stages done, an ETA, and each running
/// stage's trial, fitted to the terminal.
class StudyProgress {
 public:
  StudyProgress(int total_stages, bool quiet, std::string label = "study");
  /// A line of its own (the engine's: a Slurm job's id, ...), printed even when quiet.
  void message(const std::string& text);
  experiment::RunObserver* observer_for(const std::string& cond, int seed, experiment::EnvKind stage);
  /// The chains in the order they start and how many run at once (RunnerOptions::on_plan): the
  /// ETA then comes from experiment::StudyClock, else from the mean stage so far.
  void plan(const std::vector<experiment::Chain>& chains, int workers);
  /// Every stage's end, run or taken from an earlier run (StudyOptions::on_stage_end).
  void stage_end(const experiment::StageResult& r);
  int resumed_count() const { return resumed_; }
  void finish();

 private:
  struct Obs final : experiment::RunObserver {
    Obs(StudyProgress* p, std::string k) : owner(p), key(std::move(k)) {}
    void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override {
      owner->update(key, r.trial, s.best_hold_s);
    }
    void on_stop_pending(int, double wall_s_left) override { owner->stop_pending(key, wall_s_left); }
    StudyProgress* owner;
    std::string key;
  };
  void update(const std::string& key, int trial, double best);
  void stop_pending(const std::string& key, double wall_s_left);
  void draw(bool force);  // with mu_ held

  // the chain of (condition, seed), and each chain's number of stages
  std::size_t chain_of(const std::string& cond, int seed) const;
  std::optional<experiment::StudyClock> clock_;
  std::map<std::pair<std::string, int>, std::size_t> chain_index_;
  std::vector<std::size_t> chain_sizes_;
  double since_start_s() const;
  int total_;
  bool quiet_;
  std::string label_;
  bool tty_;
  std::mutex mu_;
  std::deque<Obs> observers_;
  std::map<std::string, std::pair<int, double>> running_;
  int done_ = 0;
  int resumed_ = 0;
  bool open_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

/// A row of table1.json as a line of stdout, capped results marked as index.md marks them:
/// "real_only  [12, >= 60 (cap), 40]  median 40  range 12 to >= 60 (cap)  (paper 1021)".
std::string table_row_text(const nlohmann::json& row);

/// A warning when the model file at `path` comes from a run that never met the stop rule
/// (its provenance, else the summary.json beside it, tells); empty otherwise.
std::string init_model_warning(const std::string& path);

}  // namespace vrl::cli
