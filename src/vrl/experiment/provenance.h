#pragma once
// Where a result comes from: the build, the command, the machine and the time. Written into
// summary.json, table1.json, sweep.json and index.md, never into run files that must be byte
// for byte the same across builds and machines (trials.csv, model.vrlm, trace.csv).

#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vrl/experiment/config.h"

namespace vrl::experiment {

/// `s` as one word a POSIX shell reads back unchanged (quoted only when it needs to be).
std::string shell_quote(const std::string& s);

/// The arguments as one line a POSIX shell reads back into the same arguments.
std::string command_line_text(int argc, const char* const* argv);

/// {"version", "command_line" (null when empty), "utc_date" (ISO 8601), "host", "cpu" (the
/// model name in /proc/cpuinfo), "build_flags"}.
nlohmann::json provenance_json(const std::string& command_line);

/// The settings of `c` that differ from the built-in defaults, as (key, TOML value) in the
/// order to_toml writes them.
std::vector<std::pair<std::string, std::string>> changed_settings(const Config& c);

/// provenance_json as a Markdown section for index.md, with the settings that differ from the
/// defaults (the full config is in config.toml beside it).
std::string provenance_markdown(const nlohmann::json& provenance, const Config& c);

}  // namespace vrl::experiment
