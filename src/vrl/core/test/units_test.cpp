#include "vrl/core/units.h"

#include <gtest/gtest.h>

namespace vrl::core {
namespace {

TEST(Units, DividesExactly) {
  EXPECT_TRUE(divides_exactly(0.02, 0.1));
  EXPECT_TRUE(divides_exactly(0.002, 0.02));
  EXPECT_TRUE(divides_exactly(0.02, 0.02));
  EXPECT_FALSE(divides_exactly(0.03, 0.1));
  EXPECT_FALSE(divides_exactly(0.02, 0.01));
  EXPECT_FALSE(divides_exactly(0.0, 0.1));
  EXPECT_EQ(steps_per(0.02, 0.1), 5);
  EXPECT_EQ(steps_per(0.001, 0.02), 20);
}

TEST(Units, Degrees) { EXPECT_DOUBLE_EQ(rad_to_deg(deg_to_rad(12.0)), 12.0); }

}  // namespace
}  // namespace vrl::core
