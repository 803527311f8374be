#include "stop.h"

#include <fmt/format.h>

#include <cmath>
#include <csignal>

#include <unistd.h>

namespace vrl::cli {

std::atomic<bool> g_stop{false};
std::atomic<bool> g_stop_now{false};
std::atomic<int> g_stop_signal{0};

namespace {
void on_signal(int sig) {
  // lock-free atomics and async-signal-safe calls only: this runs inside a signal handler
  if (g_stop_now.load()) {
    // a third signal: the user's last word, when even a stop now does not end the process
    static const char kMsg[] = "\nvrl: a third signal: ending at once, without waiting for the hardware to stop\n";
    (void)!write(STDERR_FILENO, kMsg, sizeof kMsg - 1);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  } else if (g_stop.load()) {
    g_stop_now.store(true);
  } else {
    g_stop_signal.store(sig);
    g_stop.store(true);
  }
}
}  // namespace

void install_stop_handlers() {
  static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

std::string stop_again_hint(int signal) {
  return signal == SIGINT ? "Ctrl-C again to stop now"
                          : fmt::format("send {} again to stop now", signal == SIGTERM ? "SIGTERM" : "the signal");
}

std::string stop_pending_message(const std::string& what, double wall_s_left, int signal) {
  const std::string left = std::isfinite(wall_s_left) ? fmt::format(" (at most {:.0f} s left)", std::ceil(wall_s_left)) : "";
  const std::string again = stop_again_hint(signal);
  return fmt::format("{}stopping after this trial{}; {}", what.empty() ? "" : what + ": ", left, again);
}

}  // namespace vrl::cli
