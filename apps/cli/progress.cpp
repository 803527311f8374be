#include "progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace vrl::cli {

ProgressLine::ProgressLine(std::string label, int max_trials)
    : label_(std::move(label)), max_trials_(max_trials), tty_(isatty(STDERR_FILENO) != 0) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) {
  const auto now = std::chrono::steady_clock::now();
  // a terminal redraws at 10 Hz; a log gets a line every 10 s, and on every success
  const auto gap = tty_ ? std::chrono::milliseconds(100) : std::chrono::milliseconds(10000);
  if (now - last_ < gap && !r.success && !s.reached) return;
  last_ = now;
  const std::string text =
      fmt::format("{}trial {:>5}/{} | hold {:>6.1f} s | best {:>6.1f} s | units {:>5} | successes {}",
                  label_, r.trial, max_trials_, r.hold_s, s.best_hold_s, r.units_critic,
                  s.first_success ? "since " + std::to_string(s.first_success) : std::string("none"));
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    open_ = true;
  } else {
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  std::fflush(stderr);
}

void ProgressLine::finish() {
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
}

}  // namespace vrl::cli
