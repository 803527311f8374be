#include "vrl/experiment/config.h"

#include <array>
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "vrl/core/check.h"
#include "vrl/core/config.h"

namespace vrl::experiment {

namespace {
constexpr std::array<std::string_view, 3> kEnvNames = {"sim", "virtual", "real"};
constexpr std::array<std::string_view, 2> kClockNames = {"lockstep", "realtime"};
}  // namespace

std::string_view to_string(EnvKind e) { return kEnvNames[static_cast<std::size_t>(e)]; }

void from_string(std::string_view text, EnvKind& out) {
  core::parse_choice("run.env", text, kEnvNames, out);
}

std::optional<EnvKind> find_env_kind(std::string_view text) { return core::find_choice<EnvKind>(text, kEnvNames); }

std::vector<std::string> stage_names(const std::vector<EnvKind>& stages) {
  std::vector<std::string> out;
  for (const EnvKind e : stages) out.emplace_back(to_string(e));
  return out;
}

std::string_view to_string(Clock c) { return kClockNames[static_cast<std::size_t>(c)]; }

void from_string(std::string_view text, Clock& out) {
  core::parse_choice("net.clock", text, kClockNames, out);
}

void validate(const Config& c) {
  core::require(c.run.max_trials >= 1, "run.max_trials", ">= 1", c.run.max_trials);
  core::require(c.run.max_trials <= 10000000, "run.max_trials", "in [1, 1e7]", c.run.max_trials);
  core::require(c.run.success_steps >= 1, "run.success_steps", ">= 1", c.run.success_steps);
  // 1e8 steps of 20 ms are 23 days; the step counters stay far from overflow
  core::require(c.run.success_steps <= 100000000, "run.success_steps", "in [1, 1e8]", c.run.success_steps);
  core::require(c.run.successes_to_stop >= 1, "run.successes_to_stop", ">= 1",
                c.run.successes_to_stop);
  core::require(c.run.successes_to_stop <= 100000, "run.successes_to_stop", "in [1, 1e5]",
                c.run.successes_to_stop);
  core::require(c.run.trace_seconds >= 0.0 && c.run.trace_seconds <= 3600.0, "run.trace_seconds",
                "in [0, 3600]", c.run.trace_seconds);
  core::require(c.run.checkpoint_every >= 0, "run.checkpoint_every", ">= 0", c.run.checkpoint_every);
  core::require(c.run.seed >= 0, "run.seed", ">= 0", static_cast<double>(c.run.seed));
  // rewards are of order 1 (eq. 3); far larger ones only overflow the weights
  core::require(std::abs(c.reward.alive) <= 100.0, "reward.alive", "in [-100, 100]", c.reward.alive);
  core::require(std::abs(c.reward.failure) <= 100.0, "reward.failure", "in [-100, 100]", c.reward.failure);
  learning::validate(c.learner);
  learning::validate(c.linear);
  learning::validate(c.lqr);
  // periods a robot and its simulation can keep (the net tests' 20 µs physics step the shortest);
  // a 1e-308 s step would be accepted by "> 0" and never end a trial
  core::require(c.timing.physics_dt_s >= 1e-5 && c.timing.physics_dt_s <= 0.01, "timing.physics_dt_s",
                "in [1e-05, 0.01] s", c.timing.physics_dt_s);
  core::require(c.timing.control_dt_s >= 1e-3 && c.timing.control_dt_s <= 1.0, "timing.control_dt_s",
                "in [0.001, 1] s", c.timing.control_dt_s);
  core::require(c.timing.decision_dt_s >= 1e-3 && c.timing.decision_dt_s <= 10.0, "timing.decision_dt_s",
                "in [0.001, 10] s", c.timing.decision_dt_s);
  envs::validate(c.task, c.timing);
  envs::validate(c.hardware, c.timing);
}

envs::HardwareParams calibrated_hardware() {
  envs::HardwareParams hw;
  // a stiff PA10 joint servo seen at the hand (30 Hz, no delay beyond the physics step)
  hw.arm.servo.bandwidth_hz = 30.0;
  hw.arm.servo.command_delay_s = 0.0;
  // an OPTOTRAK with two markers at 1 kHz: its frame-to-frame noise (precision), not its
  // 0.1 mm accuracy, reaches the estimator; 16 frames keep the line fit's span at 15 ms
  hw.tracker.rate_hz = 1000.0;
  hw.tracker.latency_s = 0.0;
  hw.tracker.noise_std_m = 1e-5;
  hw.tracker.dropout_prob = 0.0;
  hw.pendulum_estimator.window_frames = 16;
  // the real pole is a uniform rod, L = 1.38 m and m = 0.21 kg: its equivalent pendulum
  // 2L/3 = 0.92 m is 2 % longer than eq. (1)'s 0.9 m. Inertia about the centre m L^2 / 12;
  // hinge viscosity alpha1 = 0.01 per 20 ms for the rod's inertia about the hinge, m L^2 / 3;
  // a ball bearing's friction. Rounded as written in configs/paper.toml.
  hw.arm.pole.length_m = 0.69;
  hw.arm.pole.mass_kg = 0.21;
  hw.arm.pole.rod_inertia_kgm2 = 0.033327;
  hw.arm.pole.hinge_damping_Nms = 0.066654;
  hw.arm.pole.hinge_friction_Nm = 1e-4;
  return hw;
}

namespace {

// a run's own file: every number under [plugin], as recorded
std::vector<PluginSetting> recorded_plugin_settings(const toml::table& table) {
  std::vector<PluginSetting> out;
  if (const auto* t = table["plugin"].as_table()) {
    for (const auto& [k, v] : *t) {
      if (v.is_number()) out.push_back({std::string(k.str()), "", 0.0, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), ""});
    }
  }
  return out;
}

// the one place a config is read: every key checked, none unknown, every value validated
Config config_from_table(const toml::table& table, const std::string& source, std::vector<PluginSetting> plugin) {
  Config c;
  c.plugin = std::move(plugin);
  core::TomlReader reader(table, source);
  visit(reader, c);
  reader.reject_unknown_keys();
  validate(c);
  for (const auto& p : c.plugin) {
    if (p.value < p.min || p.value > p.max) {
      throw core::InputError(fmt::format("{}: plugin.{} must be in [{}, {}]{} (got {})", source, p.key, p.min, p.max,
                                         p.unit.empty() ? "" : " " + p.unit, p.value));
    }
  }
  return c;
}

toml::table read_with_overrides(const std::string& path, const std::vector<std::string>& overrides,
                                std::string& source) {
  toml::table table;
  source = "defaults";
  if (!path.empty()) {
    table = core::parse_toml_file(path);
    source = path;
  }
  for (const auto& o : overrides) core::apply_override(table, o);
  if (!overrides.empty()) source += " (with --set)";
  return table;
}

}  // namespace

Config load_config(const std::string& path, const std::vector<std::string>& overrides,
                   const std::vector<PluginSetting>& plugin) {
  std::string source;
  const auto table = read_with_overrides(path, overrides, source);
  return config_from_table(table, source, plugin);
}

Config load_run_config(const std::string& path) {
  std::string source;
  const auto table = read_with_overrides(path, {}, source);
  return config_from_table(table, source, recorded_plugin_settings(table));
}

Config config_from_text(const std::string& toml_text, const std::string& source) {
  const auto table = core::parse_toml_text(toml_text, source);
  return config_from_table(table, source, recorded_plugin_settings(table));
}

double Config::plugin_value(std::string_view key) const {
  for (const auto& p : plugin) {
    if (p.key == key) return p.value;
  }
  throw core::InputError(fmt::format("plugin.{}: the hardware plugin declares no such setting", key));
}

std::string to_toml(const Config& c) {
  core::TomlWriter writer;
  Config copy = c;  // the hardware visitors take non-const structs
  visit(writer, copy);
  std::ostringstream out;
  out << "# vrl run configuration: every setting, as resolved\n" << writer.text();
  return out.str();
}

}  // namespace vrl::experiment
