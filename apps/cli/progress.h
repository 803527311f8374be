#pragma once
// Progress of a run on one updating terminal line (or plain lines when not a terminal).

#include <chrono>
#include <string>

#include "vrl/experiment/learn.h"

namespace vrl::cli {

class ProgressLine final : public experiment::RunObserver {
 public:
  ProgressLine(std::string label, int max_trials);
  ~ProgressLine() override;
  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override;
  void finish();

 private:
  std::string label_;
  int max_trials_;
  bool tty_;
  bool open_ = false;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace vrl::cli
