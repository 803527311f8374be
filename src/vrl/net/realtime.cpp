#include "vrl/net/realtime.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <ctime>

#include "vrl/net/transport.h"

namespace vrl::net {

void PeriodClock::start(double start_s, double period_s) {
  start_s_ = start_s;
  period_s_ = period_s;
  k_ = 0;
  deadline_s_ = start_s;
}

double PeriodClock::wait_next() {
  ++k_;
  // absolute deadlines from the start: no drift, and a late period does not shift the others
  deadline_s_ = start_s_ + static_cast<double>(k_) * period_s_;
  timespec ts{};
  double whole = 0.0;
  const double frac = std::modf(deadline_s_, &whole);
  ts.tv_sec = static_cast<time_t>(whole);
  ts.tv_nsec = static_cast<long>(frac * 1e9);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  return monotonic_s() - deadline_s_;
}

Spread spread(std::vector<double> v) {
  Spread s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(v.size()))) - 1)];
  s.max = v.back();
  return s;
}

void TimingLog::add(const PeriodTiming& t) {
  ++periods_;
  if (t.overrun) ++overruns_;
  if (records_.size() < records_.capacity()) records_.push_back(t);
}

std::string TimingLog::csv() const {
  std::string out = "trial,period,wake_late_us,cycle_us,latency_us,overrun\n";
  for (const auto& r : records_) {
    out += fmt::format("{},{},{:.1f},{:.1f},{:.1f},{}\n", r.trial, r.period, r.wake_late_s * 1e6, r.cycle_s * 1e6,
                       r.latency_s * 1e6, r.overrun ? 1 : 0);
  }
  return out;
}

}  // namespace vrl::net
