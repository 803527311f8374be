#pragma once
// A lab's hardware as a shared library that vrl loads at run time, the way ros2_control loads a
// hardware component: `vrl learn --hardware-plugin libmylab.so` runs the stage on the environment
// the library builds (typically envs::VirtualComposition or envs::RealComposition over the lab's
// own robot::Arm, devices::InputDevice or devices::MotionTracker and a plant), with everything
// else of vrl unchanged: the learner, the run files, the live view, the record.
//
// A plugin is C++ built against the same vrl (the same headers, compiler and flags): what
// crosses the boundary is an envs::Env and an experiment::Config. The loader refuses a library
// built against another vrl build or another ABI, naming both. In the plugin:
//
//   #include "vrl/plugin/hardware_plugin.h"
//   std::unique_ptr<vrl::envs::Env> make_lab_env(const vrl::experiment::Config& c) {
//     if (c.run.env != vrl::experiment::EnvKind::kReal) return nullptr;  // not a stage of ours
//     return std::make_unique<LabRealStage>(c);
//   }
//   VRL_HARDWARE_PLUGIN("my lab's PA10 and OPTOTRAK", make_lab_env)
//
// The factory may throw core::InputError for bad settings: the message reaches the user as is.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vrl/core/build_info.h"
#include "vrl/core/check.h"
#include "vrl/envs/env.h"
#include "vrl/experiment/config.h"

namespace vrl::plugin {

/// The version of what a plugin and vrl pass each other: the entry points below and the types
/// they carry. A plugin of another ABI is refused.
inline constexpr std::uint32_t kAbi = 2;

/// One of a plugin's own settings as it declares them (VRL_HARDWARE_PLUGIN_SETTINGS): read from
/// the config's [plugin] table as plugin.KEY, checked against [min, max], written to
/// config.toml and shown by `vrl config --hardware-plugin`.
struct SettingSpec {
  const char* key;  ///< lower case letters, digits and '_'
  const char* unit;
  double default_value;
  double min;
  double max;
  const char* doc;
};

/// A loaded plugin library. Environments it made must be destroyed before it (their code is in
/// the library).
class HardwarePlugin {
 public:
  /// Loads `path` and checks its entry points, ABI and vrl build. Throws core::InputError naming
  /// the file and what is wrong.
  explicit HardwarePlugin(const std::string& path);
  ~HardwarePlugin();
  HardwarePlugin(const HardwarePlugin&) = delete;
  HardwarePlugin& operator=(const HardwarePlugin&) = delete;

  /// The name the plugin gives itself.
  const std::string& name() const { return name_; }
  /// The settings it declares (none without VRL_HARDWARE_PLUGIN_SETTINGS), their defaults as
  /// values: pass them to experiment::load_config.
  const std::vector<experiment::PluginSetting>& settings() const { return settings_; }
  const std::string& path() const { return path_; }

  /// The environment the plugin builds for the stage `c.run.env`. Throws core::InputError with
  /// the plugin's own message, or when the plugin does not build that stage.
  std::unique_ptr<envs::Env> make_env(const experiment::Config& c) const;
  /// As make_env, but null for a stage the plugin does not build (a study runs it on vrl's own).
  std::unique_ptr<envs::Env> make_env_or_null(const experiment::Config& c) const;

  /// What summary.json records of it: {"name", "path" (absolute), "bytes", "fnv1a64"}.
  nlohmann::json provenance() const;

 private:
  // the settings it declares, checked (a bad declaration refuses the plugin)
  void read_settings();
  using MakeEnv = envs::Env* (*)(const experiment::Config*, char*, std::size_t);
  std::string path_;
  std::string name_;
  std::vector<experiment::PluginSetting> settings_;
  void* handle_ = nullptr;
  MakeEnv make_ = nullptr;
  std::uint64_t hash_ = 0;
  std::uintmax_t bytes_ = 0;
};

/// The environment `plugin` builds for `c.run.env`, holding the library for as long as it lives
/// (a driver thread the watchdog gave up in the library's code keeps both). Its faults, safety
/// stops and exceptions name the plugin. Throws as HardwarePlugin::make_env.
std::shared_ptr<envs::Env> shared_env(std::shared_ptr<const HardwarePlugin> plugin, const experiment::Config& c);
/// As shared_env, null for a stage the plugin does not build.
std::shared_ptr<envs::Env> shared_env_or_null(std::shared_ptr<const HardwarePlugin> plugin,
                                              const experiment::Config& c);

}  // namespace vrl::plugin

// How the file that expands it was compiled, from the compiler's own predefined macros: the
// compiler and its version, and the settings that change the C++ library's ABI or vrl's
// arithmetic. VRL_HARDWARE_PLUGIN expands it in the plugin's own source, the loader in vrl's, and
// the loader refuses a plugin whose text differs: vrl's recorded build flags alone describe vrl,
// not the plugin.
#if defined(_GLIBCXX_DEBUG)
#define VRL_PLUGIN_CXX_DEBUG ", _GLIBCXX_DEBUG"
#else
#define VRL_PLUGIN_CXX_DEBUG ""
#endif
#if defined(_GLIBCXX_USE_CXX11_ABI) && _GLIBCXX_USE_CXX11_ABI == 0
#define VRL_PLUGIN_CXX_ABI ", the pre-C++11 std::string ABI"
#else
#define VRL_PLUGIN_CXX_ABI ""
#endif
#if defined(__FAST_MATH__)
#define VRL_PLUGIN_FAST_MATH ", -ffast-math"
#else
#define VRL_PLUGIN_FAST_MATH ""
#endif
#ifndef VRL_PLUGIN_COMPILED_WITH
#define VRL_PLUGIN_COMPILED_WITH ("compiler " __VERSION__ VRL_PLUGIN_CXX_DEBUG VRL_PLUGIN_CXX_ABI VRL_PLUGIN_FAST_MATH)
#endif

/// Declares a plugin's own settings, each a vrl::plugin::SettingSpec {key, unit, default, min,
/// max, doc}; at most once, beside VRL_HARDWARE_PLUGIN. The factory reads them with
/// `c.plugin_value("KEY")`. For example:
///   VRL_HARDWARE_PLUGIN_SETTINGS({"servo_delay_ms", "ms", 0.0, 0.0, 50.0, "the drive's added delay"})
#define VRL_HARDWARE_PLUGIN_SETTINGS(...)                                                             \
  extern "C" const ::vrl::plugin::SettingSpec* vrl_plugin_settings(std::size_t* count) {             \
    static const ::vrl::plugin::SettingSpec specs[] = {__VA_ARGS__};                                 \
    *count = sizeof specs / sizeof specs[0];                                                          \
    return specs;                                                                                     \
  }

#ifndef VRL_PLUGIN_EXPORTED_ABI
/// The ABI a plugin declares: kAbi (a test of the loader defines another before the macro).
#define VRL_PLUGIN_EXPORTED_ABI ::vrl::plugin::kAbi
#endif

/// Exports a plugin's entry points: `name` (a string literal) and `factory`, a function
/// `std::unique_ptr<vrl::envs::Env>(const vrl::experiment::Config&)` returning null for a stage
/// it does not build. Use it once, at namespace scope, in one source file of the library.
#define VRL_HARDWARE_PLUGIN(name, factory)                                                            \
  extern "C" std::uint32_t vrl_plugin_abi() { return VRL_PLUGIN_EXPORTED_ABI; }                        \
  extern "C" const char* vrl_plugin_vrl_version() { return ::vrl::core::version(); }                  \
  extern "C" const char* vrl_plugin_build_flags() { return ::vrl::core::build_flags(); }              \
  extern "C" const char* vrl_plugin_compiled_with() { return VRL_PLUGIN_COMPILED_WITH; }              \
  extern "C" const char* vrl_plugin_name() { return name; }                                           \
  extern "C" ::vrl::envs::Env* vrl_plugin_make_env(const ::vrl::experiment::Config* c, char* error,   \
                                                   std::size_t error_size) {                          \
    try {                                                                                             \
      return factory(*c).release();                                                                   \
    } catch (const std::exception& e) {                                                               \
      /* no exception crosses the library's boundary: its message does */                           \
      std::snprintf(error, error_size, "%s", e.what());                                              \
    } catch (...) {                                                                                   \
      std::snprintf(error, error_size, "%s", "an exception that is not a std::exception");          \
    }                                                                                                 \
    return nullptr;                                                                                   \
  }
