#pragma once
// How many CPUs this process may really use: its affinity mask and its cgroup's CPU quota, not
// the machine's core count (a Slurm task, a container or `taskset` gives fewer).

#include <optional>
#include <string>

namespace vrl::core {

/// CPUs in the calling thread's affinity mask, capped by the cgroup CPU quota (v2 cpu.max or
/// v1 cpu.cfs_quota_us / cpu.cfs_period_us, a fractional quota rounded up). At least 1.
int usable_cpus();

/// The CPUs a cgroup v2 cpu.max text allows ("150000 100000" -> 1.5), or nothing for "max"
/// or text that is not a quota. Exposed for tests.
std::optional<double> parse_cpu_max(const std::string& text);

}  // namespace vrl::core
