#pragma once
// The robot side's checks on every set point before the arm moves.

#include <cstdint>
#include <string>

#include "vrl/experiment/config.h"
#include "vrl/net/protocol.h"

namespace vrl::net {

/// The robot side's checks on set points (docs/protocol.md, "Safety"): workspace, velocity
/// and acceleration limits, sequence, and age. No allocation unless an event is reported.
class SetPointGuard {
 public:
  SetPointGuard(const experiment::NetParams& net, double control_dt_s);
  /// Starts a trial with the hand at rest at `home_x_m`.
  void reset(double home_x_m);
  /// Why `sp` must not be executed, or an empty string. `delay_s` is the time between the
  /// client stamping the message and its arrival (clock offset included); the smallest delay
  /// seen is taken as the offset, so a message delayed by more than the watchdog is stale.
  std::string check(const pb::SetPoint& sp, bool lockstep, double delay_s);
  /// Records an executed set point.
  void accept(const pb::SetPoint& sp);
  /// True when the violation named by the last check() must stop the arm (not a duplicate).
  bool must_stop() const { return must_stop_; }

 private:
  experiment::NetParams net_;
  double dt_;
  bool started_ = false;
  std::int64_t last_period_ = 0;
  double last_xdot_ = 0.0;
  double min_delay_ = 1e300;
  bool must_stop_ = false;
};

}  // namespace vrl::net
