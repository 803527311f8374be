#include "vrl/plugin/hardware_plugin.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "vrl/core/fnv1a.h"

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
  }
  if (!wrong.empty()) {
    dlclose(handle_);
    handle_ = nullptr;
    throw core::InputError(fmt::format("hardware plugin '{}': {}", path, wrong));
  }
  name_ = name();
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

nlohmann::json HardwarePlugin::provenance() const {
  return {{"name", name_},
          {"path", path_},
          {"bytes", bytes_},
          {"fnv1a64", fmt::format("{:016x}", hash_)}};
}

}  // namespace vrl::plugin
