#pragma once
// Each subcommand lives in its own file and registers itself here; main() runs the one parsed.

#include <CLI/CLI.hpp>

#include <atomic>
#include <charconv>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "stop.h"  // g_stop: long commands end cleanly when it turns true

namespace vrl::cli {

/// This process's command line, shell-quoted (recorded in every result's provenance).
extern std::string g_command_line;

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// An option's whole number in [lo, hi], checked on its text: CLI11 itself turns a number past
/// int64 into the largest one instead of refusing it.
inline CLI::Validator integer_in(std::int64_t lo, std::int64_t hi) {
  const auto range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        std::int64_t v = 0;
        const char* end = s.data() + s.size();
        const auto [p, ec] = std::from_chars(s.data(), end, v);
        if (ec == std::errc() && p == end && v >= lo && v <= hi) return "";
        if (ec == std::errc::invalid_argument || (ec == std::errc() && p != end)) {
          return "must be a whole number (got '" + s + "')";
        }
        return "must be in " + range + " (got " + s + ")";
      },
      "INT in " + range);
}

void add_learn_command(CLI::App& app, std::vector<Command>& out);
void add_config_command(CLI::App& app, std::vector<Command>& out);
void add_study_command(CLI::App& app, std::vector<Command>& out);
void add_node_command(CLI::App& app, std::vector<Command>& out);
void add_up_command(CLI::App& app, std::vector<Command>& out);
void add_keygen_command(CLI::App& app, std::vector<Command>& out);
void add_view_command(CLI::App& app, std::vector<Command>& out);
void add_sweep_command(CLI::App& app, std::vector<Command>& out);
void add_task_command(CLI::App& app, std::vector<Command>& out);
void add_replay_command(CLI::App& app, std::vector<Command>& out);
void add_fit_servo_command(CLI::App& app, std::vector<Command>& out);

}  // namespace vrl::cli
