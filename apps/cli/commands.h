#pragma once
// Each subcommand lives in its own file and registers itself here; main() runs the one parsed.

#include <CLI/CLI.hpp>

#include <atomic>
#include <charconv>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "stop.h"  // g_stop: long commands end cleanly when it turns true
#include "vrl/core/files.h"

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

// The options several commands share, added and checked in one place (bad values exit 2,
// naming the option): every command that takes one refuses the same values.

/// --seed: a run's seed, [0, int64 max]; -1 (the default) means "the config's run.seed".
inline CLI::Option* add_seed_option(CLI::App* cmd, std::int64_t& seed, const std::string& what) {
  return cmd->add_option("--seed", seed, what)->check(integer_in(0, std::numeric_limits<std::int64_t>::max()));
}

/// --max-trials: a trial cap, [1, int max]; 0 (the default) means "the config's run.max_trials".
inline CLI::Option* add_max_trials_option(CLI::App* cmd, int& max_trials, const std::string& what) {
  return cmd->add_option("--max-trials", max_trials, what)->check(integer_in(1, std::numeric_limits<int>::max()));
}

/// --seeds and --first-seed of a study or sweep: every seed, first + seeds - 1, fits run.seed and an int.
inline void add_seed_range_options(CLI::App* cmd, int& seeds, int& first_seed, const std::string& seeds_what) {
  cmd->add_option("--seeds", seeds, seeds_what)->check(integer_in(1, 1000));
  cmd->add_option("--first-seed", first_seed, "first seed")
      ->check(integer_in(0, std::numeric_limits<int>::max() - 1000));
}

/// --jobs: parallel chains of the local engine, [0, 1024]; 0 means the CPUs this process may use.
inline CLI::Option* add_jobs_option(CLI::App* cmd, int& jobs) {
  return cmd->add_option("--jobs", jobs, "parallel chains with --engine local (default: the CPUs this process may use)")
      ->check(integer_in(0, 1024));
}

/// --port: a TCP port, [0, 65535]; 0 is an ephemeral one.
inline CLI::Option* add_port_option(CLI::App* cmd, int& port, const std::string& what) {
  return cmd->add_option("--port", port, what)->check(integer_in(0, 65535));
}

/// Why `ep` is not a node's endpoint, tcp://HOST:PORT (a host name, an IPv4 address or a
/// bracketed IPv6 one, and a port in [1, 65535]); "" when it is one.
inline std::string endpoint_problem(const std::string& ep) {
  const std::string expected = "expected tcp://HOST:PORT, e.g. tcp://127.0.0.1:47810";
  const std::string not_one = "'" + ep + "' is not an endpoint: ";
  if (ep.rfind("tcp://", 0) != 0) return not_one + expected;
  const std::string rest = ep.substr(6);
  const auto colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0) return not_one + "it names no host and port; " + expected;
  const std::string host = rest.substr(0, colon), port = rest.substr(colon + 1);
  const bool v6 = host.size() > 2 && host.front() == '[' && host.back() == ']';
  for (char ch : v6 ? host.substr(1, host.size() - 2) : host) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '-' || ch == '_' || (v6 && ch == ':');
    if (!ok) return not_one + "'" + host + "' is not a host; " + expected;
  }
  int p = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || p < 1 || p > 65535) {
    return not_one + "its port '" + port + "' is not in [1, 65535]; " + expected;
  }
  return "";
}

/// An option holding a node's endpoint (endpoint_problem).
inline CLI::Validator endpoint() {
  return CLI::Validator([](std::string& s) { return endpoint_problem(s); }, "tcp://HOST:PORT");
}

/// An option naming a `what` ("config file") read as a whole regular file: refuses an empty
/// path, one that does not exist (unless `missing_ok`: the reader names it then), a folder, a
/// FIFO, a device or a socket, saying which it is.
inline CLI::Validator input_file(const std::string& what, bool missing_ok = false) {
  return CLI::Validator(
      [what, missing_ok](std::string& s) -> std::string {
        if (s.empty()) return "the path is empty: name a " + what;
        const auto problem = core::input_file_problem(s, what);
        if (problem.empty() || (missing_ok && problem == "does not exist")) return "";
        return what + " '" + s + "' " + problem;
      },
      "FILE");
}

/// An option whose value may not be empty ('' would otherwise mean "not given").
inline CLI::Validator non_empty(const std::string& hint) {
  return CLI::Validator([hint](std::string& s) -> std::string { return s.empty() ? "is empty: " + hint : ""; },
                        "TEXT");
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
