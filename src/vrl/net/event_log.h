#pragma once
// Where a node's safety events and link faults go.

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <string_view>

#include "vrl/net/transport.h"

namespace vrl::net {

/// The wall-clock time now in UTC, ISO-8601 with milliseconds: "2026-12-16T14:30:05.123Z".
std::string utc_stamp();

/// Where safety events and link faults go: one line each, "[<UTC ISO-8601>] <node>: <cause>", to
/// stderr and, when opened, to a file that is flushed at every line. Safe to call from several
/// threads (a server's authenticator logs refused clients from its own).
class EventLog {
 public:
  explicit EventLog(std::string node) : node_(std::move(node)) {}
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;
  /// Also writes to `path` (appending). Throws core::InputError when it cannot be opened.
  void open(const std::string& path);
  void log(std::string_view cause);
  /// Events logged so far.
  std::uint64_t count() const { return count_.load(); }
  /// Why a line could not be written to the file ("" while every line was): the file keeps
  /// its whole lines, and the caller reports this at the end of the run.
  std::string write_error() const {
    std::lock_guard<std::mutex> lock(mu_);
    return write_error_;
  }
  /// When false, lines go only to the file.
  void set_echo(bool echo) { echo_ = echo; }
  /// A callback for a server's security events (ServerSecurity::log) that logs here.
  SecurityLog security_log() {
    return [this](const std::string& line) { log(line); };
  }

 private:
  std::string node_;
  mutable std::mutex mu_;
  std::FILE* file_ = nullptr;
  std::string path_;
  std::string write_error_;
  std::atomic<std::uint64_t> count_{0};
  bool echo_ = true;
};

}  // namespace vrl::net
