// A lab's plugin in its smallest form: the real stage on the lab's own pieces. Here the pieces
// are vrl's stand-ins (envs::RealStandIns), so the plugin's runs are vrl's own byte for byte; a
// lab puts its arm and tracker classes in their place (docs/hardware.md, section 3b).
#include <cstdint>
#include <memory>

#include "vrl/envs/arm_envs.h"
#include "vrl/plugin/hardware_plugin.h"

namespace {

std::unique_ptr<vrl::envs::Env> make_lab_env(const vrl::experiment::Config& c) {
  if (c.run.env != vrl::experiment::EnvKind::kReal) return nullptr;  // vrl's own for the other stages
  return std::make_unique<vrl::envs::RealEnv>(c.task, c.timing, c.hardware, static_cast<std::uint64_t>(c.run.seed));
}

}  // namespace

VRL_HARDWARE_PLUGIN("an out-of-tree example", make_lab_env)
