#pragma once
// An environment run under the safety supervisor's watchdog: its resets and steps run on a
// driver thread while the caller's thread watches the clock, the hardware call in progress and
// the user's stop. A call that does not return in time, or a stop while one hangs, e-stops the
// hardware and gives the driver thread up (it is never joined), so that the run still ends with
// every file whole.

#include <atomic>
#include <memory>
#include <string>
#include <string_view>

#include "vrl/envs/env.h"

namespace vrl::envs {

/// Runs `inner` on a driver thread under a watchdog (docs/safety.md). The watched calls are
/// those the inner environment marks on its call_monitor(); an environment without one is timed
/// whole (a reset or a step). When the watchdog fires:
///  - the other pieces are e-stopped at once (inner.estop from the watching thread), the trial
///    is void, and safety_stop() names the piece and the call;
///  - the driver thread is given up: it keeps `inner` (and what `inner` holds) alive, and makes
///    no further hardware call when it wakes (safety::Abandoned).
/// Control samples reach the observer once each decision returns. Exceptions thrown by `inner`
/// reach the caller.
class WatchedEnv final : public Env {
 public:
  /// `call_timeout_s`: safety.call_timeout_s. `stop_now` (may be null) set asynchronously gives
  /// a hung call up at once.
  WatchedEnv(std::shared_ptr<Env> inner, double call_timeout_s, const std::atomic<bool>* stop_now);
  ~WatchedEnv() override;
  WatchedEnv(const WatchedEnv&) = delete;
  WatchedEnv& operator=(const WatchedEnv&) = delete;

  std::string_view name() const override { return name_; }
  /// Throws core::InputError once the driver thread was given up.
  Observation reset(core::Rng& rng) override;
  StepResult step(double u_m, core::Rng& rng) override;
  int control_steps_per_decision() const override { return steps_per_decision_; }
  double control_dt_s() const override { return control_dt_s_; }
  std::string_view fault() const override;
  void shutdown() override;
  void estop(std::string_view reason) override;
  std::string_view safety_stop() const override;
  std::int64_t late_periods() const override;
  bool paced() const override { return paced_; }
  bool needs_watchdog() const override { return false; }
  /// Whether the driver thread was given up.
  bool abandoned() const { return abandoned_; }

 private:
  struct Shared;
  enum class Job { kReset, kStep, kShutdown, kEstop };
  static void drive(const std::shared_ptr<Shared>& sh);
  // hands a job to the driver and watches it; false when the watchdog gave the driver up
  bool run(Job job, double u_m, core::Rng& rng);
  void give_up(const std::string& why);

  std::shared_ptr<Shared> sh_;
  std::string name_;
  std::string who_;  // the name and whose code runs it, for messages
  int steps_per_decision_;
  double control_dt_s_;
  bool paced_;
  double call_timeout_s_;
  const std::atomic<bool>* stop_now_;
  bool abandoned_ = false;
  std::string stop_reason_;
  Observation last_obs_;
};

}  // namespace vrl::envs
