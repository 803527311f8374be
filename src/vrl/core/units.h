#pragma once

#include <numbers>

namespace vrl::core {

inline constexpr double kPi = std::numbers::pi;
constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

/// True when `period` is a whole multiple of `base` (both in seconds), within 1e-9 relative.
bool divides_exactly(double base, double period);

/// Number of `base` steps in `period`; requires divides_exactly(base, period).
int steps_per(double base, double period);

}  // namespace vrl::core
