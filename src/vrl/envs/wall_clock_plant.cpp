#include "vrl/envs/wall_clock_plant.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "vrl/core/config.h"

namespace vrl::envs {

namespace {

double steady_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void steady_sleep_until_s(double t_s) {
  // rounded up, so that a step never returns before its deadline
  std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
      std::chrono::ceil<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t_s))));
}

}  // namespace

WallClockPlant::WallClockPlant(double physics_dt_s, Clock clock)
    : dt_s_(physics_dt_s), clock_(std::move(clock)) {
  core::require(physics_dt_s > 0.0 && physics_dt_s <= 0.1, "timing.physics_dt_s", "in (0, 0.1]",
                physics_dt_s);
  if (!clock_.now_s) clock_.now_s = steady_now_s;
  if (!clock_.sleep_until_s) clock_.sleep_until_s = steady_sleep_until_s;
}

void WallClockPlant::begin_trial(double) {
  started_ = false;
  period_late_s_ = 0.0;
}

void WallClockPlant::begin_period(std::int64_t, double, double, bool) { period_late_s_ = 0.0; }

void WallClockPlant::physics_step(double t_s, bool, core::Rng&) {
  const double now = clock_.now_s();
  // the trial's first step fixes its origin: it is due now
  if (!started_) {
    origin_s_ = now - t_s;
    started_ = true;
    return;
  }
  const double due = origin_s_ + t_s;
  if (now > due + dt_s_) {
    ++overruns_;
    period_late_s_ = std::max(period_late_s_, now - due);
    return;
  }
  if (now < due) clock_.sleep_until_s(due);
}

double WallClockPlant::trial_time_s() const { return started_ ? clock_.now_s() - origin_s_ : 0.0; }

}  // namespace vrl::envs
