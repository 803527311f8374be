#pragma once
// The MuJoCo side of an ArmWorld, for code that includes MuJoCo itself (benchmarks and tests);
// the rest of vrl sees ArmWorld through arm_world.h alone.

#include <mujoco/mujoco.h>

#include "vrl/physics/arm_world.h"

namespace vrl::physics {

/// A copy of the model exactly as `world` steps it (the pole's parameters applied, inert geoms
/// hidden), so that a benchmark can run MuJoCo's own mj_step on the same model. The caller
/// frees it with mj_deleteModel.
mjModel* copy_mujoco_model(const ArmWorld& world);

}  // namespace vrl::physics
