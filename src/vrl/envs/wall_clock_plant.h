#pragma once
// The plant of a composition over real hardware: the world moves by itself, so a physics step
// only keeps time.

#include <cstdint>
#include <functional>

#include "vrl/envs/arm_envs.h"

namespace vrl::envs {

/// An envs::Plant for a lab's own arm, device and tracker (docs/hardware.md, section 3). A
/// composition calls physics_step once per `timing.physics_dt_s` of trial time; this plant
/// returns from it when the wall clock reaches that trial time, so the loop runs at the
/// hardware's pace. A trial's clock starts at its first physics step (the warm-up's first,
/// at a negative trial time): trial time = wall clock − the trial's origin. The lab's device and
/// tracker stamp their readings with trial_time_s(). A step whose deadline has already passed
/// by more than one physics step returns at once and counts as an overrun, and the period's
/// lateness (period_lateness_s) tells the composition, whose supervisor holds the arm and voids
/// the trial when it is too late (safety.max_overrun_s, safety.max_late_periods): no burst of
/// catch-up set points follows a stall.
class WallClockPlant final : public Plant {
 public:
  /// The clock, replaceable for tests: `now_s` reads a monotonic clock in seconds and
  /// `sleep_until_s` returns when it reaches the given time. Empty members mean
  /// std::chrono::steady_clock and std::this_thread::sleep_until.
  struct Clock {
    std::function<double()> now_s;
    std::function<void(double)> sleep_until_s;
  };

  /// Throws core::InputError unless 0 < physics_dt_s <= 0.1.
  explicit WallClockPlant(double physics_dt_s, Clock clock = {});

  /// The next physics step starts the trial's clock again.
  void begin_trial(double theta0_rad) override;
  /// Starts measuring the period's lateness.
  void begin_period(std::int64_t index, double t_start_s, double t_end_s, bool hold) override;
  /// Returns when trial time reaches `t_s`. `hold` and `rng` are the simulation's: the real
  /// world cannot be held, and it samples its own sensors.
  void physics_step(double t_s, bool hold, core::Rng& rng) override;

  /// Trial time now, in seconds: what the lab's sensors stamp their readings with. Before the
  /// trial's first physics step it is 0.
  double trial_time_s() const;
  /// How late the period's latest late step began (0 when every one was on time).
  double period_lateness_s() const override { return period_late_s_; }
  bool paced() const override { return true; }
  /// Steps that began more than one physics step after their deadline, over the plant's life.
  std::int64_t overruns() const { return overruns_; }

 private:
  double dt_s_;
  Clock clock_;
  bool started_ = false;
  double origin_s_ = 0.0;
  std::int64_t overruns_ = 0;
  double period_late_s_ = 0.0;
};

}  // namespace vrl::envs
