#pragma once
// Shared set-up for the physics tests: parameters, sampling and reference motions.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "vrl/physics/arm_world.h"

namespace vrl::physics::testing {

inline ArmParams arm_params(bool with_pole) {
  ArmParams p;
  p.model_path =
      std::string(VRL_SOURCE_DIR) + (with_pole ? "/models/arm_pole.xml" : "/models/arm.xml");
  p.pole.enabled = with_pole;
  return p;
}

/// Minimum-jerk move from x0 to x1 in duration T: position, velocity, acceleration at t.
struct MinJerk {
  double x0, x1, T;
  double s(double t) const { return std::clamp(t / T, 0.0, 1.0); }
  double x(double t) const {
    const double u = s(t);
    return x0 + (x1 - x0) * (10 * u * u * u - 15 * u * u * u * u + 6 * u * u * u * u * u);
  }
  double xd(double t) const {
    const double u = s(t);
    if (t <= 0 || t >= T) return 0.0;
    return (x1 - x0) / T * (30 * u * u - 60 * u * u * u + 30 * u * u * u * u);
  }
  double xdd(double t) const {
    const double u = s(t);
    if (t <= 0 || t >= T) return 0.0;
    return (x1 - x0) / (T * T) * (60 * u - 180 * u * u + 120 * u * u * u);
  }
};

}  // namespace vrl::physics::testing
