#include "vrl/net/event_log.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "vrl/core/check.h"

namespace vrl::net {

EventLog::~EventLog() {
  if (file_ != nullptr) std::fclose(file_);
}

void EventLog::open(const std::string& path) {
  if (file_ != nullptr) std::fclose(file_);
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) throw core::InputError("cannot open the event log '" + path + "': " + std::strerror(errno));
  path_ = path;
}

std::string utc_stamp() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  std::tm tm{};
  gmtime_r(&ts.tv_sec, &tm);
  char buf[40];
  const auto n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  VRL_CHECK(n > 0);
  return fmt::format("{}.{:03d}Z", std::string_view(buf, n), static_cast<int>(ts.tv_nsec / 1000000));
}

void EventLog::log(std::string_view cause) {
  std::lock_guard<std::mutex> lock(mu_);
  ++count_;
  // wall-clock UTC, so a line can be set beside other machines' logs (a monotonic clock
  // counts from each machine's boot)
  const std::string t = utc_stamp();
  if (echo_) std::fprintf(stderr, "[%s] %s: %.*s\n", t.c_str(), node_.c_str(), static_cast<int>(cause.size()), cause.data());
  if (file_ != nullptr && write_error_.empty()) {
    const int n = std::fprintf(file_, "[%s] %s: %.*s\n", t.c_str(), node_.c_str(), static_cast<int>(cause.size()),
                               cause.data());
    if (n < 0 || std::fflush(file_) != 0) {
      write_error_ = fmt::format("writing the event log '{}' failed: {}", path_, std::strerror(errno));
    }
  }
}

}  // namespace vrl::net
