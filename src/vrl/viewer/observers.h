#pragma once
// Small observers for wiring a run to several listeners: fan-outs that pass every event to a
// fixed list, and a pacer that holds a simulation to a multiple of real time for watching.

#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <thread>

#include "vrl/core/check.h"
#include "vrl/envs/env.h"
#include "vrl/experiment/learn.h"

namespace vrl::viewer {

/// A trial's learner decisions in three means (sigma, |TD error|, V), as the live view's curves
/// and the recording's replay_trials.csv show them. Nothing is allocated.
class DecisionMeans {
 public:
  void reset() { *this = DecisionMeans{}; }
  void add(const learning::Decision& d) {
    ++n_;
    sigma_ += d.sigma;
    abs_td_ += std::abs(d.td_error);
    value_ += d.value;
  }
  std::int64_t count() const { return n_; }
  // a trial without decisions reads as zeros
  double sigma() const { return sigma_ / denominator(); }
  double abs_td_error() const { return abs_td_ / denominator(); }
  double value() const { return value_ / denominator(); }

 private:
  double denominator() const { return n_ > 0 ? static_cast<double>(n_) : 1.0; }
  std::int64_t n_ = 0;
  double sigma_ = 0.0, abs_td_ = 0.0, value_ = 0.0;
};

/// Passes every run event to up to four observers, in order. Null entries are skipped.
class RunFanout final : public experiment::RunObserver {
 public:
  RunFanout(std::initializer_list<experiment::RunObserver*> to) {
    VRL_CHECK(to.size() <= kMax);
    for (auto* o : to) {
      if (o != nullptr) to_[n_++] = o;
    }
  }
  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override {
    for (std::size_t i = 0; i < n_; ++i) to_[i]->on_trial(r, s);
  }
  void on_decision(int trial, const envs::Observation& obs, const learning::Decision& d) override {
    for (std::size_t i = 0; i < n_; ++i) to_[i]->on_decision(trial, obs, d);
  }
  void on_stop_pending(int trial, double wall_s_left) override {
    for (std::size_t i = 0; i < n_; ++i) to_[i]->on_stop_pending(trial, wall_s_left);
  }

 private:
  static constexpr std::size_t kMax = 4;
  std::array<experiment::RunObserver*, kMax> to_{};
  std::size_t n_ = 0;
};

/// Passes every control step to up to four observers, in order. Null entries are skipped.
class ControlFanout final : public envs::ControlObserver {
 public:
  ControlFanout(std::initializer_list<envs::ControlObserver*> to) {
    VRL_CHECK(to.size() <= kMax);
    for (auto* o : to) {
      if (o != nullptr) to_[n_++] = o;
    }
  }
  void on_control_step(const envs::ControlSample& s) override {
    for (std::size_t i = 0; i < n_; ++i) to_[i]->on_control_step(s);
  }

 private:
  static constexpr std::size_t kMax = 4;
  std::array<envs::ControlObserver*, kMax> to_{};
  std::size_t n_ = 0;
};

/// Holds the run to `speed` times real time by sleeping in the control step when the
/// simulated clock runs ahead of the wall clock; a run that is slower is left alone. This is
/// the one observer that waits on purpose: a simulation runs far faster than a person can
/// watch. Speed 0 (or less) never waits.
class Pacer final : public envs::ControlObserver {
 public:
  Pacer(double speed, double control_dt_s) : speed_(speed), dt_(control_dt_s) {}

  void on_control_step(const envs::ControlSample& /*s*/) override {
    if (speed_ <= 0.0) return;
    const auto now = Clock::now();
    if (!started_) {
      anchor_ = now;
      sim_s_ = 0.0;
      started_ = true;
    }
    sim_s_ += dt_;
    const auto due = anchor_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(sim_s_ / speed_));
    // far behind (a stall, a breakpoint): start again from now instead of rushing to catch up
    if (now - due > std::chrono::milliseconds(250)) {
      anchor_ = now;
      sim_s_ = 0.0;
      return;
    }
    if (due > now) std::this_thread::sleep_until(due);
  }

 private:
  using Clock = std::chrono::steady_clock;
  double speed_;
  double dt_;
  bool started_ = false;
  Clock::time_point anchor_{};
  double sim_s_ = 0.0;
};

}  // namespace vrl::viewer
