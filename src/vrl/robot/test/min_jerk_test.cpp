#include "vrl/robot/min_jerk.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "vrl/core/check.h"

namespace vrl::robot {
namespace {

TEST(MinJerk, EndPointsAndRestAtBothEnds) {
  const MinJerkMove m({0.02, 0.0, 0.0}, 0.05, 0.1);
  EXPECT_DOUBLE_EQ(m.at(0.0).x_m, 0.02);
  EXPECT_NEAR(m.at(0.1 - 1e-12).x_m, 0.05, 1e-9);
  EXPECT_NEAR(m.at(1e-12).xdot_m_s, 0.0, 1e-8);
  EXPECT_NEAR(m.at(0.1 - 1e-12).xdot_m_s, 0.0, 1e-8);
  EXPECT_NEAR(m.at(1e-12).xddot_m_s2, 0.0, 1e-6);
  EXPECT_NEAR(m.at(0.1 - 1e-12).xddot_m_s2, 0.0, 1e-6);
}

TEST(MinJerk, MatchesClosedFormAndPeakSpeed) {
  const double d = 0.03, T = 0.1;
  const MinJerkMove m({0.0, 0.0, 0.0}, d, T);
  for (double tau : {0.1, 0.25, 0.5, 0.8}) {
    const double closed = d * (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5));
    EXPECT_NEAR(m.at(tau * T).x_m, closed, 1e-12);
  }
  // peak speed 1.875 D / T at mid-move; mid-point is D/2
  EXPECT_NEAR(m.at(T / 2).xdot_m_s, 1.875 * d / T, 1e-10);
  EXPECT_NEAR(m.at(T / 2).x_m, d / 2, 1e-12);
  // peak acceleration 10/sqrt(3) D / T^2 at tau = 1/2 - sqrt(3)/6
  EXPECT_NEAR(m.at(T * (0.5 - std::sqrt(3.0) / 6)).xddot_m_s2, 10 / std::sqrt(3.0) * d / (T * T), 1e-8);
}

TEST(MinJerk, VelocityIsDerivativeOfPosition) {
  const MinJerkMove m({0.01, 0.2, -3.0}, -0.02, 0.1);
  const double h = 1e-6;
  for (double t : {0.013, 0.047, 0.081}) {
    EXPECT_NEAR((m.at(t + h).x_m - m.at(t - h).x_m) / (2 * h), m.at(t).xdot_m_s, 1e-7);
    EXPECT_NEAR((m.at(t + h).xdot_m_s - m.at(t - h).xdot_m_s) / (2 * h), m.at(t).xddot_m_s2, 1e-5);
  }
  // non-zero start state is honoured
  EXPECT_NEAR(m.at(0).xdot_m_s, 0.2, 1e-12);
  EXPECT_NEAR(m.at(0).xddot_m_s2, -3.0, 1e-12);
}

TEST(MinJerk, MeanAccelerationIsVelocityChange) {
  const MinJerkMove m({0.0, 0.0, 0.0}, 0.01, 0.1);
  double sum = 0;
  for (int i = 0; i < 5; ++i) sum += m.mean_acceleration(0.02 * i, 0.02 * (i + 1)) * 0.02;
  EXPECT_NEAR(sum, 0.0, 1e-15);
}

TEST(Planner, RejectsPeriodsThatDoNotDivide) {
  PlannerParams p;
  p.setpoint_period_s = 0.03;
  EXPECT_THAT([&] { validate(p); },
              ::testing::ThrowsMessage<core::InputError>(
                  ::testing::HasSubstr("must be a whole number of planner.setpoint_period_s")));
}

}  // namespace
}  // namespace vrl::robot
