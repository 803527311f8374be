#include "vrl/robot/arm.h"

#include <cmath>

namespace vrl::robot {

std::string_view to_string(ArmState s) {
  switch (s) {
    case ArmState::kInactive: return "inactive";
    case ArmState::kActive: return "active";
    case ArmState::kFault: return "fault";
  }
  return "unknown";
}

void IdealArm::activate(double home_x_m) {
  last_ = SetPoint{};
  last_.target.x_m = home_x_m;
  have_seq_ = false;
  fault_.clear();
  state_ = ArmState::kActive;
}

void IdealArm::command(const SetPoint& sp) {
  if (state_ != ArmState::kActive) return;
  const auto& h = sp.target;
  if (!std::isfinite(h.x_m) || !std::isfinite(h.xdot_m_s) || !std::isfinite(h.xddot_m_s2)) {
    fault_ = "set point is not finite";
    state_ = ArmState::kFault;
    return;
  }
  if (have_seq_ && sp.seq <= last_.seq) {
    fault_ = "set point sequence did not increase";
    state_ = ArmState::kFault;
    return;
  }
  last_ = sp;
  have_seq_ = true;
}

HandMeasurement IdealArm::measure() const {
  return {last_.t_s, last_.target, state_ == ArmState::kActive};
}

}  // namespace vrl::robot
