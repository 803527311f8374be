#include "vrl/experiment/provenance.h"

#include <fmt/format.h>
#include <unistd.h>

#include <ctime>
#include <fstream>
#include <map>
#include <sstream>

#include "vrl/core/build_info.h"

namespace vrl::experiment {
namespace {

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      if (c != std::string::npos) return line.substr(line.find_first_not_of(" \t", c + 1));
    }
  }
  return "unknown";
}

std::vector<std::pair<std::string, std::string>> flatten(const std::string& toml) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(toml);
  std::string line, section;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      continue;
    }
    const auto eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    out.emplace_back(section + "." + line.substr(0, eq), line.substr(eq + 3));
  }
  return out;
}

}  // namespace

std::string shell_quote(const std::string& s) {
  if (!s.empty() &&
      s.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=/.,:@%") ==
          std::string::npos) {
    return s;
  }
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

std::string command_line_text(int argc, const char* const* argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += fmt::format("{}{}", i ? " " : "", shell_quote(argv[i]));
  return s;
}

nlohmann::json provenance_json(const std::string& command_line) {
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) != 0) host[0] = '\0';
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char date[32];
  std::strftime(date, sizeof(date), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return {{"version", core::version()},
          {"command_line",
           command_line.empty() ? nlohmann::json(nullptr) : nlohmann::json(command_line)},
          {"utc_date", date},
          {"host", host},
          {"cpu", cpu_model()},
          {"build_flags", core::build_flags()}};
}

std::vector<std::pair<std::string, std::string>> changed_settings(const Config& c) {
  const Config d;
  std::map<std::string, std::string> defaults;
  for (auto& [k, v] : flatten(to_toml(d))) defaults[k] = v;
  std::vector<std::pair<std::string, std::string>> out;
  for (auto& [k, v] : flatten(to_toml(c))) {
    const auto it = defaults.find(k);
    if (it == defaults.end() || it->second != v) out.emplace_back(k, v);
  }
  return out;
}

std::string provenance_markdown(const nlohmann::json& p, const Config& c) {
  const auto str = [&](const char* k) {
    return p.contains(k) && p[k].is_string() ? p[k].get<std::string>() : "—";
  };
  std::string md = "## Provenance\n\n";
  md += fmt::format("- vrl {} ({})\n- command: `{}`\n- {} on {} ({})\n\n", str("version"),
                    str("build_flags"), str("command_line"), str("utc_date"), str("host"),
                    str("cpu"));
  const auto changed = changed_settings(c);
  if (changed.empty()) {
    md +=
        "Settings: the built-in defaults (`vrl config` prints them; config.toml holds every "
        "one).\n";
  } else {
    md +=
        "Settings that differ from the built-in defaults (config.toml holds every one):\n\n| "
        "setting | value | default |\n|---|---|---|\n";
    const Config d;
    std::map<std::string, std::string> defaults;
    for (auto& [k, v] : flatten(to_toml(d))) defaults[k] = v;
    for (const auto& [k, v] : changed)
      md += fmt::format("| {} | {} | {} |\n", k, v, defaults.count(k) ? defaults[k] : "—");
  }
  return md;
}

}  // namespace vrl::experiment
