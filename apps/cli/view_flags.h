#pragma once
// The live view's flags, spelled the same on every command that serves a view.

#include <CLI/CLI.hpp>

#include <string>

#include "vrl/viewer/run_view.h"

namespace vrl::cli {

/// Adds --view, --view-host, --view-port and --view-speed, bound to `flags`. Every help text
/// starts with `prefix` (e.g. "learner: "); `view_help` and `speed_help` say what this command
/// shows and how it is paced.
inline void add_view_flags(CLI::App* cmd, viewer::ViewFlags& flags, const std::string& prefix,
                           const std::string& view_help, const std::string& speed_help) {
  cmd->add_flag("--view", flags.view, prefix + view_help);
  cmd->add_option("--view-host", flags.host, prefix + "address the view binds (default 127.0.0.1)");
  cmd->add_option("--view-port", flags.port, prefix + "port of the view (default 0: a free one)");
  cmd->add_option("--view-speed", flags.speed, prefix + speed_help);
}

}  // namespace vrl::cli
