// The vrl command: learning runs, the paper's study, nodes, the live view.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

#include "commands.h"
#include "stop.h"
#include "vrl/core/build_info.h"
#include "vrl/core/check.h"
#include "vrl/experiment/provenance.h"
#include "vrl/safety/supervisor.h"

namespace vrl::cli {
std::string g_command_line;
}  // namespace vrl::cli

namespace {
// the parsed command, its errors reported with the exit codes of docs/exit-codes.md
int run_command(const std::vector<vrl::cli::Command>& commands) {
  try {
    for (const auto& c : commands) {
      if (!c.app->parsed()) continue;
      const int rc = c.run();
      // what the command printed is checked too (stdout on a full disk)
      if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
        std::fprintf(stderr, "vrl: error: writing the standard output failed\n");
        return rc == 0 ? 2 : rc;
      }
      return rc;
    }
  } catch (const vrl::core::InputError& e) {
    std::fprintf(stderr, "vrl: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    // not one of vrl's checks (a failed system call, no memory): still a message, not an abort
    std::fprintf(stderr, "vrl: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vrl: robot task learning by reinforcement learning in virtual space"};
  app.set_version_flag("--version", std::string("vrl ") + vrl::core::version() + " (" + vrl::core::build_flags() + ")");
  app.require_subcommand(1);
  vrl::cli::g_command_line = vrl::experiment::command_line_text(argc, argv);
  std::vector<vrl::cli::Command> commands;
  // one line per command file
  vrl::cli::add_learn_command(app, commands);
  vrl::cli::add_config_command(app, commands);
  vrl::cli::add_study_command(app, commands);
  vrl::cli::add_node_command(app, commands);
  vrl::cli::add_up_command(app, commands);
  vrl::cli::add_keygen_command(app, commands);
  vrl::cli::add_view_command(app, commands);
  vrl::cli::add_sweep_command(app, commands);
  vrl::cli::add_task_command(app, commands);
  vrl::cli::add_replay_command(app, commands);
  vrl::cli::add_fit_servo_command(app, commands);

  // exit codes are documented in docs/exit-codes.md
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    // bad usage, reported and counted as any other bad input
    std::fprintf(stderr, "vrl: error: %s (see vrl --help)\n", e.what());
    return 2;
  }
  vrl::cli::install_stop_handlers();
  const int rc = run_command(commands);
  // a driver thread given up in a lab's code may still run: the process ends without running
  // destructors that thread may be using (its hardware was e-stopped when it was given up)
  if (vrl::safety::abandoned_threads() > 0) {
    std::fflush(stdout);
    std::fflush(stderr);
    std::_Exit(rc);
  }
  return rc;
}
