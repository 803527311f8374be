#include "vrl/plugin/hardware_plugin.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <type_traits>

#include "vrl/core/fnv1a.h"
#include "vrl/safety/supervisor.h"

namespace vrl::plugin {

namespace fs = std::filesystem;

namespace {

// the library's bytes, hashed as summary.json records them
std::uint64_t file_hash(const fs::path& p, std::uintmax_t& bytes) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw core::InputError(fmt::format("hardware plugin '{}': cannot read it", p.string()));
  std::array<char, 65536> buf{};
  std::uint64_t h = core::kFnv1aOffset;
  bytes = 0;
  while (in) {
    in.read(buf.data(), buf.size());
    const auto n = static_cast<std::size_t>(in.gcount());
    h = core::fnv1a(buf.data(), n, h);
    bytes += n;
  }
  return h;
}

}  // namespace

HardwarePlugin::HardwarePlugin(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw core::InputError(fmt::format("hardware plugin '{}': no such file", path));
  }
  path_ = fs::absolute(path).lexically_normal().string();
  hash_ = file_hash(path_, bytes_);
  // a path with a slash, so dlopen takes this file and not one found on the library path
  handle_ = dlopen(path_.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle_ == nullptr) {
    const char* why = dlerror();
    throw core::InputError(
        fmt::format("hardware plugin '{}': cannot load it: {}", path, why ? why : "unknown"));
  }
  const auto need = [&](const char* symbol) {
    dlerror();
    void* p = dlsym(handle_, symbol);
    if (p == nullptr) {
      dlclose(handle_);
      handle_ = nullptr;
      throw core::InputError(
          fmt::format("hardware plugin '{}': not a vrl hardware plugin (no {}; "
                      "declare it with VRL_HARDWARE_PLUGIN)",
                      path, symbol));
    }
    return p;
  };
  const auto abi = reinterpret_cast<std::uint32_t (*)()>(need("vrl_plugin_abi"))();
  const auto version = reinterpret_cast<const char* (*)()>(need("vrl_plugin_vrl_version"));
  const auto flags = reinterpret_cast<const char* (*)()>(need("vrl_plugin_build_flags"));
  const auto name = reinterpret_cast<const char* (*)()>(need("vrl_plugin_name"));
  // ABI 1's plugins have no vrl_plugin_compiled_with: their ABI number refuses them first
  const auto compiled = abi == kAbi ? reinterpret_cast<const char* (*)()>(need("vrl_plugin_compiled_with")) : nullptr;
  make_ = reinterpret_cast<MakeEnv>(need("vrl_plugin_make_env"));
  // the types that cross the boundary are vrl's: the same ABI, the same build, or nothing
  std::string wrong;
  if (abi != kAbi) {
    wrong = fmt::format("it speaks plugin ABI {}, this vrl speaks {}", abi, kAbi);
  } else if (std::strcmp(version(), core::version()) != 0) {
    wrong = fmt::format("it was built against vrl {}, this is vrl {}; rebuild it against this vrl",
                        version(), core::version());
  } else if (std::strcmp(flags(), core::build_flags()) != 0) {
    wrong =
        fmt::format("it was built with '{}', this vrl with '{}'; rebuild it with this vrl's flags",
                    flags(), core::build_flags());
  } else if (std::strcmp(compiled(), VRL_PLUGIN_COMPILED_WITH) != 0) {
    // the plugin's own compile, from its own source (its copy of vrl's build flags says nothing of it)
    wrong = fmt::format("it was compiled with '{}', this vrl with '{}'; rebuild it with this vrl's compiler and flags",
                        compiled(), VRL_PLUGIN_COMPILED_WITH);
  }
  if (!wrong.empty()) {
    dlclose(handle_);
    handle_ = nullptr;
    throw core::InputError(fmt::format("hardware plugin '{}': {}", path, wrong));
  }
  name_ = name();
  read_settings();
}

void HardwarePlugin::read_settings() {
  // optional: a plugin without settings exports none
  const auto declared = reinterpret_cast<const SettingSpec* (*)(std::size_t*)>(dlsym(handle_, "vrl_plugin_settings"));
  if (declared == nullptr) return;
  std::size_t n = 0;
  const SettingSpec* specs = declared(&n);
  const auto refuse = [&](const std::string& why) {
    dlclose(handle_);
    handle_ = nullptr;
    throw core::InputError(fmt::format("hardware plugin '{}' ({}): {}", name_, path_, why));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const auto& d = specs[i];
    const std::string key = d.key != nullptr ? d.key : "";
    const bool word = !key.empty() && std::all_of(key.begin(), key.end(), [](char ch) {
      return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
    });
    if (!word) refuse(fmt::format("its setting {} has the key '{}': use lower case letters, digits and '_'", i + 1, key));
    for (const auto& s : settings_) {
      if (s.key == key) refuse(fmt::format("it declares the setting '{}' twice", key));
    }
    if (!std::isfinite(d.default_value) || std::isnan(d.min) || std::isnan(d.max) || d.min > d.default_value ||
        d.default_value > d.max) {
      refuse(fmt::format("its setting '{}' has the default {} outside its range [{}, {}]", key, d.default_value, d.min,
                         d.max));
    }
    settings_.push_back({key, d.unit != nullptr ? d.unit : "", d.default_value, d.min, d.max,
                         d.doc != nullptr ? d.doc : ""});
  }
}

HardwarePlugin::~HardwarePlugin() {
  if (handle_ != nullptr) dlclose(handle_);
}

std::unique_ptr<envs::Env> HardwarePlugin::make_env_or_null(const experiment::Config& c) const {
  std::array<char, 1024> error{};
  std::unique_ptr<envs::Env> env(make_(&c, error.data(), error.size()));
  if (env == nullptr && error[0] != '\0') {
    throw core::InputError(fmt::format("hardware plugin '{}': {}", name_, error.data()));
  }
  return env;
}

std::unique_ptr<envs::Env> HardwarePlugin::make_env(const experiment::Config& c) const {
  if (auto env = make_env_or_null(c)) return env;
  throw core::InputError(fmt::format("hardware plugin '{}' ({}) does not build the {} stage", name_,
                                     path_, experiment::to_string(c.run.env)));
}

namespace {

// a plugin's environment as vrl runs it: every fault, safety stop and exception names the
// plugin, and the library stays loaded while the environment lives
class PluginEnv final : public envs::Env, private envs::ControlObserver {
 public:
  PluginEnv(std::shared_ptr<const HardwarePlugin> plugin, std::unique_ptr<envs::Env> inner)
      : plugin_(std::move(plugin)), inner_(std::move(inner)), origin_(fmt::format("hardware plugin '{}'", plugin_->name())), prefix_(origin_ + ": ") {
    inner_->set_observer(this);
  }
  ~PluginEnv() override { inner_.reset(); }  // before the library

  std::string_view name() const override { return inner_->name(); }
  envs::Observation reset(core::Rng& rng) override {
    return named_call([&] { return inner_->reset(rng); });
  }
  envs::StepResult step(double u_m, core::Rng& rng) override {
    return named_call([&] { return inner_->step(u_m, rng); });
  }
  int control_steps_per_decision() const override { return inner_->control_steps_per_decision(); }
  double control_dt_s() const override { return inner_->control_dt_s(); }
  std::string_view fault() const override { return named(inner_->fault(), fault_text_); }
  void shutdown() override {
    named_call([&] { return inner_->shutdown(); });
  }
  void estop(std::string_view reason) override {
    named_call([&] { return inner_->estop(reason); });
  }
  std::string_view safety_stop() const override { return named(inner_->safety_stop(), stop_text_); }
  std::int64_t late_periods() const override { return inner_->late_periods(); }
  bool paced() const override { return inner_->paced(); }
  bool needs_watchdog() const override { return inner_->needs_watchdog(); }
  safety::CallMonitor* call_monitor() override { return inner_->call_monitor(); }
  std::string_view origin() const override { return origin_; }

 private:
  void on_control_step(const envs::ControlSample& s) override {
    if (observer_ != nullptr) observer_->on_control_step(s);
  }
  // a call into the plugin, its exceptions naming the plugin; a given-up thread's stop passes
  // as it is, so that the watchdog's driver recognises it
  template <class F>
  std::invoke_result_t<F&> named_call(F&& f) const {
    try {
      return f();
    } catch (const safety::Abandoned&) {
      throw;
    } catch (const std::exception& e) {
      throw core::InputError(prefix_ + e.what());
    }
  }
  // only on a fault: the text is built when it is read
  std::string_view named(std::string_view why, std::string& text) const {
    if (why.empty()) return why;
    text = prefix_ + std::string(why);
    return text;
  }

  std::shared_ptr<const HardwarePlugin> plugin_;
  std::unique_ptr<envs::Env> inner_;
  std::string origin_;
  std::string prefix_;
  mutable std::string fault_text_;
  mutable std::string stop_text_;
};

}  // namespace

std::shared_ptr<envs::Env> shared_env_or_null(std::shared_ptr<const HardwarePlugin> plugin,
                                              const experiment::Config& c) {
  auto env = plugin->make_env_or_null(c);
  if (env == nullptr) return nullptr;
  // the observer goes to the plugin's environment, which runs the periods
  return std::make_shared<PluginEnv>(std::move(plugin), std::move(env));
}

std::shared_ptr<envs::Env> shared_env(std::shared_ptr<const HardwarePlugin> plugin, const experiment::Config& c) {
  auto env = plugin->make_env(c);
  return std::make_shared<PluginEnv>(std::move(plugin), std::move(env));
}

nlohmann::json HardwarePlugin::provenance() const {
  return {{"name", name_},
          {"path", path_},
          {"bytes", bytes_},
          {"fnv1a64", fmt::format("{:016x}", hash_)}};
}

}  // namespace vrl::plugin
