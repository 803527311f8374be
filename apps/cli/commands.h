#pragma once
// Each subcommand lives in its own file and registers itself here; main() runs the one parsed.

#include <CLI/CLI.hpp>

#include <atomic>
#include <functional>
#include <vector>

#include "stop.h"  // g_stop: long commands end cleanly when it turns true

namespace vrl::cli {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

void add_learn_command(CLI::App& app, std::vector<Command>& out);
void add_config_command(CLI::App& app, std::vector<Command>& out);
void add_study_command(CLI::App& app, std::vector<Command>& out);
void add_node_command(CLI::App& app, std::vector<Command>& out);
void add_up_command(CLI::App& app, std::vector<Command>& out);
void add_keygen_command(CLI::App& app, std::vector<Command>& out);
void add_view_command(CLI::App& app, std::vector<Command>& out);

}  // namespace vrl::cli
