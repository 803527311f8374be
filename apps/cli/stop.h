#pragma once
// Stopping a command by signal: the first SIGINT or SIGTERM asks a run to end after its trial,
// a second one to end now (the trial void, every file whole).

#include <atomic>
#include <string>

namespace vrl::cli {

/// Set by the first SIGINT/SIGTERM; long commands end cleanly when it turns true.
extern std::atomic<bool> g_stop;
/// Set by the second: a run ends at once, its trial in progress void.
extern std::atomic<bool> g_stop_now;
/// The signal that set g_stop (SIGINT or SIGTERM), 0 before.
extern std::atomic<int> g_stop_signal;

/// Installs the handler of SIGINT and SIGTERM that sets the flags above.
void install_stop_handlers();

/// "Ctrl-C again to stop now", or for SIGTERM "send SIGTERM again to stop now".
std::string stop_again_hint(int signal);

/// What to tell the user when a run will stop after its trial: "stopping after this trial (at
/// most 597 s left); Ctrl-C again to stop now". `what` names the run (may be empty);
/// `wall_s_left` may be NaN (not known yet). After SIGTERM nobody pressed Ctrl-C, so the hint
/// names the signal instead.
std::string stop_pending_message(const std::string& what, double wall_s_left, int signal);

}  // namespace vrl::cli
