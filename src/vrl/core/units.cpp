#include "vrl/core/units.h"

#include <cmath>

#include "vrl/core/check.h"

namespace vrl::core {

bool divides_exactly(double base, double period) {
  if (!(base > 0.0) || !(period > 0.0)) return false;
  const double n = std::round(period / base);
  return n >= 1.0 && std::abs(n * base - period) <= 1e-9 * period;
}

int steps_per(double base, double period) {
  VRL_CHECK(divides_exactly(base, period));
  return static_cast<int>(std::lround(period / base));
}

}  // namespace vrl::core
