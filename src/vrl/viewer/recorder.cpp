#include "vrl/viewer/recorder.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "vrl/core/check.h"
#include "vrl/core/files.h"
#include "vrl/core/units.h"

namespace vrl::viewer {
namespace fs = std::filesystem;

Recorder::Recorder(std::string out_dir, double control_dt_s, RecordOptions options)
    : dir_(std::move(out_dir)), opt_(options) {
  if (opt_.every < 1) throw core::InputError(fmt::format("record every {} trials: must be 1 or more", opt_.every));
  buf_.reserve(static_cast<std::size_t>(std::max(0.0, opt_.seconds) / control_dt_s + 0.5));
}

bool Recorder::wanted(int trial) const {
  return recorded_ < opt_.max_recorded && (trial == 1 || trial % opt_.every == 0);
}

// opened on the first event: the run has created its folder by then
void Recorder::open() {
  if (replay_) return;
  const fs::path dir(dir_);
  replay_ = std::make_unique<core::RowFile>(dir / "replay.csv");
  stats_ = std::make_unique<core::RowFile>(dir / "replay_trials.csv");
  replay_->append("trial,t_s,x_command_m,x_measured_m,theta_deg\n");
  stats_->append("trial,decisions,mean_sigma,mean_abs_td_error,mean_value\n");
}

void Recorder::on_control_step(const envs::ControlSample& s) {
  if (recording_ && buf_.size() < buf_.capacity()) buf_.push_back(s);
}

void Recorder::on_decision(int trial, const envs::Observation& /*obs*/, const learning::Decision& d) {
  if (trial != trial_) {
    open();
    trial_ = trial;
    recording_ = wanted(trial);
    buf_.clear();
    means_.reset();
  }
  means_.add(d);
}

void Recorder::on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& /*s*/) {
  open();
  // each file a whole trial at a time: a full disk leaves both with complete rows only, and the
  // error names the file and the reason
  stats_->append(fmt::format("{},{},{:.6g},{:.6g},{:.6g}\n", r.trial, means_.count(), means_.sigma(),
                             means_.abs_td_error(), means_.value()));
  const bool record = recording_ && r.trial == trial_;
  recording_ = false;
  if (record) {
    std::string out;
    for (const auto& s : buf_) {
      out += fmt::format("{},{:.2f},{:.6f},{:.6f},{:.5f}\n", r.trial, s.t_s, s.x_command_m, s.x_measured_m,
                         s.theta_rad * 180.0 / core::kPi);
    }
    replay_->append(out);
    ++recorded_;
  }
}

}  // namespace vrl::viewer
