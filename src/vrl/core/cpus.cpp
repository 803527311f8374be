#include "vrl/core/cpus.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

namespace vrl::core {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// the process's cgroup folder under /sys/fs/cgroup for `controller` ("" = the v2 hierarchy)
std::string cgroup_path(const std::string& controller) {
  std::ifstream f("/proc/self/cgroup");
  std::string line;
  while (std::getline(f, line)) {
    const auto a = line.find(':');
    const auto b = line.find(':', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    const std::string ctrls = line.substr(a + 1, b - a - 1);
    const std::string path = line.substr(b + 1);
    if (controller.empty()
            ? ctrls.empty()
            : ("," + ctrls + ",").find("," + controller + ",") != std::string::npos) {
      return path;
    }
  }
  return {};
}

std::optional<double> cgroup_quota() {
  // v2: the process's own cgroup, then its parents up to the root (a quota may sit above)
  if (const auto rel = cgroup_path(""); !rel.empty()) {
    std::string p = rel;
    std::optional<double> q;
    while (true) {
      if (auto v = parse_cpu_max(read_text("/sys/fs/cgroup" + (p == "/" ? "" : p) + "/cpu.max"))) {
        q = q ? std::min(*q, *v) : *v;
      }
      if (p.empty() || p == "/") break;
      const auto cut = p.find_last_of('/');
      p = cut == 0 || cut == std::string::npos ? "/" : p.substr(0, cut);
    }
    if (q) return q;
  }
  // v1
  for (const std::string mount : {"/sys/fs/cgroup/cpu,cpuacct", "/sys/fs/cgroup/cpu"}) {
    const std::string rel = cgroup_path("cpu");
    for (const std::string& dir : {mount + rel, mount}) {
      std::istringstream qs(read_text(dir + "/cpu.cfs_quota_us")),
          ps(read_text(dir + "/cpu.cfs_period_us"));
      long long quota = 0, period = 0;
      if ((qs >> quota) && (ps >> period) && quota > 0 && period > 0) {
        return static_cast<double>(quota) / static_cast<double>(period);
      }
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<double> parse_cpu_max(const std::string& text) {
  std::istringstream s(text);
  std::string quota;
  long long period = 0;
  if (!(s >> quota >> period) || quota == "max" || period <= 0) return std::nullopt;
  try {
    std::size_t used = 0;
    const long long q = std::stoll(quota, &used);
    if (used != quota.size() || q <= 0) return std::nullopt;
    return static_cast<double>(q) / static_cast<double>(period);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

int usable_cpus() {
  int n = 0;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) n = CPU_COUNT(&set);
  if (n <= 0) n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (const auto q = cgroup_quota())
    n = std::min(n, std::max(1, static_cast<int>(std::ceil(*q - 1e-9))));
  return std::max(1, n);
}

}  // namespace vrl::core
