#pragma once
// The realtime clock of the control loop: periods on CLOCK_MONOTONIC with absolute deadlines
// (a late period never shifts the ones after it), and the per-period timing record.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace vrl::net {

/// Absolute deadlines start + k * period on the monotonic clock.
class PeriodClock {
 public:
  /// Starts the schedule: the first deadline is `start_s + period_s`.
  void start(double start_s, double period_s);
  /// Sleeps until the next deadline (clock_nanosleep, TIMER_ABSTIME) and returns how late it
  /// woke, in s (the period's jitter; >= 0 unless the clock is coarse).
  double wait_next();
  /// The deadline just waited for.
  double deadline_s() const { return deadline_s_; }
  double period_s() const { return period_s_; }

 private:
  double start_s_ = 0.0;
  double period_s_ = 0.02;
  std::int64_t k_ = 0;
  double deadline_s_ = 0.0;
};

/// One control period's timing.
struct PeriodTiming {
  std::int64_t trial = 0;
  std::int64_t period = 0;
  double wake_late_s = 0.0;   ///< woke this long after the deadline (jitter)
  double cycle_s = 0.0;       ///< set point out to observation in (all three nodes)
  double latency_s = 0.0;     ///< device capture (source stamp) to the next set point sent
  bool overrun = false;       ///< the period's work ended after the next deadline
};

/// Median, 99th percentile and maximum of a sample.
struct Spread {
  double median = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  std::size_t n = 0;
};

/// The spread of `values` (copied and sorted).
Spread spread(std::vector<double> values);

/// Timing of every period, in a buffer allocated once (records beyond capacity are counted
/// in the statistics of overruns but not kept).
class TimingLog {
 public:
  explicit TimingLog(std::size_t capacity = 0) { records_.reserve(capacity); }
  void reserve(std::size_t capacity) { records_.reserve(capacity); }
  void add(const PeriodTiming& t);
  const std::vector<PeriodTiming>& records() const { return records_; }
  std::uint64_t overruns() const { return overruns_; }
  /// Periods so far; safe to read while the control thread runs.
  std::uint64_t periods() const { return periods_.load(); }
  /// The records as CSV with a header line.
  std::string csv() const;

 private:
  std::vector<PeriodTiming> records_;
  std::uint64_t overruns_ = 0;
  std::atomic<std::uint64_t> periods_{0};
};

}  // namespace vrl::net
