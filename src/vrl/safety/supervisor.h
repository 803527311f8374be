#pragma once
// The safety supervisor of a composition: the one place that decides when the hardware stops,
// in the shape of ros2_control's on_error / on_shutdown and libfranka's reflexes. Every piece of
// hardware of a run is registered with it; on a fault every piece is e-stopped, at a normal end
// every piece is deactivated, once each, before anything is destroyed. A safety stop is latched
// for the rest of the run: recovery is explicit (a new run, --init from the last model).
// docs/safety.md states each guarantee beside the test that proves it.

#include <atomic>
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "vrl/core/lifecycle.h"
#include "vrl/devices/input_device.h"
#include "vrl/devices/tracker.h"
#include "vrl/robot/arm.h"

namespace vrl::safety {

/// The limits the supervisor enforces ([safety] in the config).
struct SafetyParams {
  /// A hardware call that has not returned after this long is hung: the other pieces are
  /// e-stopped, the trial is void, the run ends, and the calling thread is abandoned.
  double call_timeout_s = 2.0;
  /// |arm's measured hand − the set point of the period| beyond this e-stops the arm.
  double max_tracking_error_m = 0.05;
  /// An arm measurement older than this (trial time) is stale: a fault.
  double max_measure_age_s = 0.05;
  /// |arm's measured hand| beyond this e-stops the arm: the workspace along x.
  double workspace_x_m = 0.3;
  /// A control period that begins later than this on a wall-clock plant holds the arm and
  /// voids the trial.
  double max_overrun_s = 0.01;
  /// This many late control periods in a row (each more than a physics step late) do the same.
  int max_late_periods = 3;
};

/// Throws core::InputError naming the first value out of its range.
void validate(const SafetyParams& p);

/// Which hardware call is running now, read by a watchdog on another thread. Lock-free; it
/// stamps calls only once enabled (a watched composition), so that an unwatched one pays one
/// branch a call.
class CallMonitor {
 public:
  /// A call observed while it ran.
  struct Call {
    int piece = -1;            ///< index of the piece (Supervisor::name), -1 when none runs
    const char* what = "";     ///< the call ("command", "poll", ...)
    double started_s = 0.0;    ///< steady-clock seconds
  };

  /// Names the next piece (in the order of their indices); only before enable().
  void add_name(std::string name) { names_.push_back(std::move(name)); }
  /// The name of piece `i` ("" for none).
  std::string_view piece_name(int i) const {
    return i >= 0 && i < static_cast<int>(names_.size()) ? std::string_view(names_[static_cast<std::size_t>(i)])
                                                         : std::string_view();
  }
  void enable() { enabled_.store(true, std::memory_order_relaxed); }
  bool enabled() const { return enabled_.load(std::memory_order_relaxed); }
  /// Marks the start of a call on `piece` (`what` must be a string literal). Throws Abandoned
  /// once the watchdog gave the calling thread up, so that it makes no further call.
  void enter(int piece, const char* what);
  void leave();
  /// The call running now (piece -1 when none).
  Call current() const;
  /// Gives the calling thread up: its next enter() throws Abandoned.
  void abandon() { abandoned_.store(true); }
  bool abandoned() const { return abandoned_.load(); }

 private:
  std::atomic<bool> enabled_{false};
  std::atomic<bool> abandoned_{false};
  std::atomic<int> piece_{-1};
  std::atomic<const char*> what_{""};
  std::atomic<double> started_s_{0.0};
  std::vector<std::string> names_;
};

/// Thrown on an abandoned thread at its next hardware call, to unwind it without touching the
/// hardware again.
class Abandoned : public std::exception {
 public:
  const char* what() const noexcept override { return "the watchdog gave this thread up"; }
};

/// Marks one hardware call for the monitor (nothing when it is not enabled).
class CallScope {
 public:
  CallScope(CallMonitor& m, int piece, const char* what) : m_(m.enabled() ? &m : nullptr) {
    if (m_ != nullptr) m_->enter(piece, what);
  }
  ~CallScope() {
    if (m_ != nullptr) m_->leave();
  }
  CallScope(const CallScope&) = delete;
  CallScope& operator=(const CallScope&) = delete;

 private:
  CallMonitor* m_;
};

/// Seconds on the steady clock, as CallMonitor stamps them.
double steady_now_s();

/// The pieces of one composition and what stops them.
class Supervisor {
 public:
  explicit Supervisor(const SafetyParams& p);

  /// Registers a piece under `name` ("arm", "device", "tracker"); returns its index. The piece
  /// must outlive the supervisor. Its estop() may be called from another thread (the
  /// watchdog's) while a call of another piece hangs.
  int add(std::string name, robot::Arm& arm);
  int add(std::string name, devices::InputDevice& device);
  int add(std::string name, devices::MotionTracker& tracker);
  /// Registers a part whose calls are watched but that has no stop of its own (a plant).
  int add(std::string name);

  const SafetyParams& params() const { return p_; }
  CallMonitor& monitor() { return monitor_; }
  /// The name a piece was registered under ("" for -1).
  std::string_view name(int piece) const;

  /// Checks the arm's own measurement at trial time `t_s` against the set point of the period,
  /// `x_command_m`: not valid, not finite, stale (older than max_measure_age_s or from the
  /// future), outside the workspace, or off its set point by more than max_tracking_error_m.
  /// In the warm-up (`warmup`) only validity, finiteness and the workspace are checked: the arm
  /// holds and keeps its own clock there. Returns true when it may go on; otherwise latches a
  /// safety stop with the reason (read by stop_reason()) and e-stops every piece.
  bool check_arm(const robot::HandMeasurement& m, double t_s, double x_command_m, bool warmup);

  /// Latches a safety stop for `reason` and e-stops every piece, the one at `last` (a hung one,
  /// or -1) last. Only the first reason is kept; each piece is e-stopped once.
  void safety_stop(std::string_view reason, int last = -1);
  /// E-stops every piece (once each), the one at `last` (a hung one, or -1) last, without
  /// latching a safety stop: a fault of the run, not of the hardware's limits (an exception, a
  /// signal).
  void estop_all(std::string_view reason, int last = -1);
  /// The normal end: deactivates every piece that was not e-stopped, once each.
  void deactivate_all();
  /// A trial starts: the pieces are live again (their run-end stops are armed anew), unless a
  /// safety stop latched.
  void begin_trial();
  /// Why a safety stop latched; empty while none did.
  std::string_view stop_reason() const { return reason_; }

 private:
  struct Piece {
    std::string name;
    robot::Arm* arm = nullptr;
    devices::InputDevice* device = nullptr;
    devices::MotionTracker* tracker = nullptr;
    bool stopped = false;  // e-stopped or deactivated by the supervisor at a run's end
  };
  void estop_piece(Piece& p, std::string_view reason);

  SafetyParams p_;
  CallMonitor monitor_;
  std::vector<Piece> pieces_;
  std::string reason_;
};

/// Threads the watchdog gave up over the process's life. A process that has some must end by
/// std::_Exit once its files are written: a hung call can be in any library's code, so nothing
/// may be destroyed under it.
int abandoned_threads();
/// Counts one more (envs::WatchedEnv).
void count_abandoned_thread();

}  // namespace vrl::safety
