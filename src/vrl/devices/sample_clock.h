#pragma once
// The sampling schedule shared by the simulated devices: samples fall on t0 + k / rate, where
// t0 is the first time seen after a restart.

#include <cmath>
#include <cstdint>

namespace vrl::devices {

/// Decides, for each simulated time a device is fed, whether a sample is due.
class SampleClock {
 public:
  explicit SampleClock(double rate_hz) : period_s_(1.0 / rate_hz) {}

  /// Forgets the schedule; the next time seen becomes t0 (a trial may restart time).
  void restart() { started_ = false; }

  enum class Tick { kWait, kDue, kBackwards };

  /// Records `t_s` and says whether a sample is due. kBackwards leaves the clock untouched, so
  /// last_s() still holds the time it went back from.
  Tick tick(double t_s) {
    if (started_ && t_s < last_s_ - kTimeEps) return Tick::kBackwards;
    last_s_ = t_s;
    if (!started_) {
      started_ = true;
      t0_s_ = t_s;
      next_k_ = 0;
    }
    return t_s + kTimeEps < t0_s_ + static_cast<double>(next_k_) * period_s_ ? Tick::kWait : Tick::kDue;
  }

  /// After a sample at `t_s`: skips every slot up to now, so a feed slower than the rate gives
  /// one sample per call.
  void taken(double t_s) {
    next_k_ = static_cast<std::uint64_t>(std::floor((t_s + kTimeEps - t0_s_) / period_s_)) + 1;
  }

  double last_s() const { return last_s_; }

 private:
  static constexpr double kTimeEps = 1e-9;
  double period_s_;
  bool started_ = false;
  double t0_s_ = 0.0;
  std::uint64_t next_k_ = 0;
  double last_s_ = 0.0;
};

}  // namespace vrl::devices
