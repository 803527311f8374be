#include "vrl/core/data_dir.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <vector>

#include "vrl/core/check.h"

namespace vrl::core {

namespace fs = std::filesystem;

namespace {

bool holds_models(const fs::path& dir) {
  std::error_code ec;
  return fs::is_directory(dir / "models", ec);
}

// the nearest ancestor of `file` with share/vrl/models, or empty
fs::path share_above(const fs::path& file, std::vector<std::string>& looked) {
  std::error_code ec;
  fs::path at = fs::weakly_canonical(file, ec);
  if (ec || at.empty()) return {};
  if (std::find(looked.begin(), looked.end(), at.parent_path().string()) == looked.end()) {
    looked.push_back(at.parent_path().string());
  }
  for (fs::path dir = at.parent_path(); !dir.empty(); dir = dir.parent_path()) {
    if (holds_models(dir / "share" / "vrl")) return dir / "share" / "vrl";
    if (dir == dir.root_path()) break;
  }
  return {};
}

}  // namespace

std::string data_dir() {
  if (const char* env = std::getenv("VRL_DATA_DIR"); env != nullptr && *env != '\0') {
    if (!holds_models(env)) {
      throw InputError(fmt::format("VRL_DATA_DIR is '{}', which holds no models/ folder (it names vrl's "
                                   "share/vrl, e.g. /usr/share/vrl)",
                                   env));
    }
    return env;
  }
  std::vector<std::string> looked;
  // the file this code was linked into: the program, the Python module or a plugin
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&data_dir), &info) != 0 && info.dli_fname != nullptr) {
    if (auto d = share_above(info.dli_fname, looked); !d.empty()) return d.string();
  }
  // a plugin's host: the program that loaded it
  if (auto d = share_above("/proc/self/exe", looked); !d.empty()) return d.string();
  std::string where;
  for (const auto& l : looked) where += (where.empty() ? "" : ", ") + l;
  throw InputError(fmt::format("vrl's data folder (share/vrl with models/) is in no folder above {}; "
                               "set VRL_DATA_DIR to it",
                               where.empty() ? std::string("this program") : where));
}

std::string data_path(const std::string& relative) { return (fs::path(data_dir()) / relative).string(); }

}  // namespace vrl::core
