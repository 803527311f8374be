// A lab's plugin as docs/hardware.md section 3b shows it: the lab's own arm class inside the
// public compositions, for the virtual and the real stage. Here the arm forwards every call to the
// MuJoCo stand-in, as a lab tests its class before the real arm moves, so the plugin's runs must
// be the stand-ins' byte for byte.

#ifdef VRL_TEST_WRONG_ABI
// the same library declaring an ABI to come, for the loader's test
#define VRL_PLUGIN_EXPORTED_ABI (::vrl::plugin::kAbi + 1)
#endif

#ifdef VRL_TEST_OTHER_COMPILER
// the same library as if another compiler had built it
#define VRL_PLUGIN_COMPILED_WITH "compiler 0.0 (a test)"
#endif

#include <memory>

#include "vrl/core/check.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/plugin/hardware_plugin.h"
#include "vrl/test_util/forwarding_arm.h"

namespace {

using namespace vrl;

std::uint64_t seed(const experiment::Config& c) { return static_cast<std::uint64_t>(c.run.seed); }

struct VirtualPieces {
  explicit VirtualPieces(const experiment::Config& c)
      : sim(c.task, c.timing, c.hardware), arm(sim.arm) {}
  envs::VirtualStandIns sim;
  test_util::ForwardingArm arm;
};

class LabVirtual final : private VirtualPieces, public envs::VirtualComposition {
 public:
  explicit LabVirtual(const experiment::Config& c)
      : VirtualPieces(c),
        VirtualComposition(c.task, c.timing, c.hardware, seed(c), arm, sim.device, sim.plant) {}
};

struct RealPieces {
  explicit RealPieces(const experiment::Config& c)
      : sim(c.task, c.timing, c.hardware), arm(sim.arm) {}
  envs::RealStandIns sim;
  test_util::ForwardingArm arm;
};

class LabReal final : private RealPieces, public envs::RealComposition {
 public:
  explicit LabReal(const experiment::Config& c)
      : RealPieces(c),
        RealComposition(c.task, c.timing, c.hardware, seed(c), arm, sim.tracker, sim.plant) {}
};

std::unique_ptr<envs::Env> make_lab_env(const experiment::Config& c) {
  // a lab's own rule about its hardware, refused with a message of its own
  if (c.hardware.warmup_s > 1.0)
    throw core::InputError("the lab's tracker needs a warm-up of at most 1 s");
  switch (c.run.env) {
    case experiment::EnvKind::kVirtual:
      return std::make_unique<LabVirtual>(c);
    case experiment::EnvKind::kReal:
      return std::make_unique<LabReal>(c);
    case experiment::EnvKind::kSim:
      break;
  }
  return nullptr;  // the simulation stage is vrl's own
}

}  // namespace

VRL_HARDWARE_PLUGIN("vrl test lab", make_lab_env)
