// The vrl command: learning runs, the paper's study, nodes, the live view.

#include <CLI/CLI.hpp>

#include <cstdio>
#include <vector>

#include "commands.h"
#include "stop.h"
#include "vrl/core/check.h"

int main(int argc, char** argv) {
  CLI::App app{"vrl: robot task learning by reinforcement learning in virtual space"};
  app.require_subcommand(1);
  std::vector<vrl::cli::Command> commands;
  // one line per command file
  vrl::cli::add_learn_command(app, commands);
  vrl::cli::add_config_command(app, commands);
  vrl::cli::add_study_command(app, commands);
  vrl::cli::add_node_command(app, commands);
  vrl::cli::add_up_command(app, commands);
  vrl::cli::add_keygen_command(app, commands);
  vrl::cli::add_view_command(app, commands);

  CLI11_PARSE(app, argc, argv);
  vrl::cli::install_stop_handlers();
  try {
    for (const auto& c : commands) {
      if (c.app->parsed()) return c.run();
    }
  } catch (const vrl::core::InputError& e) {
    std::fprintf(stderr, "vrl: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
