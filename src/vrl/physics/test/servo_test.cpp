// The hand servo against textbook second-order facts, the pure delay and the IK.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>
#include <vector>

#include "helpers.h"
#include "vrl/physics/arm_world.h"

namespace vrl::physics {
namespace {

using testing::arm_params;
using testing::MinJerk;

// unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), zeta < 1
double second_order_step(double wn, double zeta, double t) {
  if (t <= 0.0) return 0.0;
  const double r = std::sqrt(1.0 - zeta * zeta);
  const double wd = wn * r;
  return 1.0 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / r * std::sin(wd * t));
}

// first time the response crosses `level`, by bisection before the first peak
double second_order_crossing(double wn, double zeta, double level) {
  double lo = 0.0, hi = std::numbers::pi / (wn * std::sqrt(1.0 - zeta * zeta));
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (second_order_step(wn, zeta, mid) < level ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// first time a sampled signal crosses `level`, linearly interpolated
double sampled_crossing(const std::vector<double>& t, const std::vector<double>& y, double level) {
  for (std::size_t i = 1; i < y.size(); ++i) {
    if (y[i - 1] < level && y[i] >= level) {
      return t[i - 1] + (level - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1]);
    }
  }
  return -1.0;
}

struct StepCase {
  double bandwidth_hz;
  double zeta;
};

class ServoStep : public ::testing::TestWithParam<StepCase> {};

TEST_P(ServoStep, HandFollowsSecondOrderAfterPureDelay) {
  const StepCase c = GetParam();
  ArmParams p = arm_params(false);
  p.servo.bandwidth_hz = c.bandwidth_hz;
  p.servo.damping_ratio = c.zeta;
  ArmWorld w(p);
  const double step = 0.01;
  const double delay = p.servo.command_delay_s;
  w.reset(0.0);
  w.command_hand(step);

  std::vector<double> t{0.0}, y{0.0};
  double max_dz = 0.0;
  while (w.time_s() < 1.5) {
    w.step(0.001);
    t.push_back(w.time_s());
    y.push_back(w.hand_x_m() / step);
    max_dz = std::max(max_dz, std::abs(w.hand_z_m() - p.hand_height_m));
  }

  // nothing moves until the delayed command reaches the servo
  for (std::size_t i = 0; i < t.size() && t[i] <= delay + 1e-12; ++i) {
    EXPECT_LT(std::abs(y[i]), 1e-7) << "t = " << t[i];
  }
  EXPECT_GT(y[static_cast<std::size_t>(std::lround((delay + 0.003) / 0.001))], 1e-5);

  const double wn = 2.0 * std::numbers::pi * c.bandwidth_hz;
  const double rise_pred =
      second_order_crossing(wn, c.zeta, 0.9) - second_order_crossing(wn, c.zeta, 0.1);
  const double rise = sampled_crossing(t, y, 0.9) - sampled_crossing(t, y, 0.1);
  const double os_pred = std::exp(-c.zeta * std::numbers::pi / std::sqrt(1.0 - c.zeta * c.zeta));
  const double os = *std::max_element(y.begin(), y.end()) - 1.0;
  double shape_err = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    shape_err = std::max(shape_err, std::abs(y[i] - second_order_step(wn, c.zeta, t[i] - delay)));
  }
  std::printf(
      "servo %.1f Hz zeta %.2f: rise %.2f ms (2nd order %.2f), overshoot %.2f%% (%.2f%%), "
      "max shape error %.2f%%, final %.4f mm, max |dz| %.4f mm\n",
      c.bandwidth_hz, c.zeta, rise * 1e3, rise_pred * 1e3, os * 100, os_pred * 100, shape_err * 100,
      y.back() * step * 1e3, max_dz * 1e3);

  EXPECT_NEAR(rise, rise_pred, 0.25 * rise_pred);
  EXPECT_NEAR(os, os_pred, 0.02);
  EXPECT_LT(shape_err, 0.05);
  EXPECT_NEAR(y.back() * step, step, 1e-4);
  EXPECT_LT(max_dz, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Cases, ServoStep,
                         ::testing::Values(StepCase{6.0, 0.8}, StepCase{4.0, 0.5},
                                           StepCase{10.0, 0.3}));

TEST(Servo, StaticGainError) {
  ArmParams p = arm_params(false);
  p.home_x_m = 0.05;
  p.servo.tracking_gain_error = 0.02;
  ArmWorld w(p);
  w.command_hand(0.15);
  w.step(2.0);
  // the hand settles at home + (1 + e) (x - home)
  EXPECT_NEAR(w.hand_x_m(), 0.05 + 1.02 * 0.10, 1e-5);
}

TEST(Servo, NoDelayMovesAtOnce) {
  ArmParams p = arm_params(false);
  p.servo.command_delay_s = 0.0;
  ArmWorld w(p);
  w.command_hand(0.01);
  w.step(0.002);
  EXPECT_GT(w.hand_x_m(), 1e-6);
}

TEST(Servo, TracksMinimumJerkMoveWithDelay) {
  ArmParams p = arm_params(false);
  ArmWorld w(p);
  const MinJerk mj{-0.2, 0.2, 1.0};
  w.reset(-0.2);
  double max_x_err = 0.0, max_a_err = 0.0, max_dz = 0.0;
  while (w.time_s() < 1.3) {
    const double t = w.time_s();
    w.command_hand(mj.x(t), mj.xd(t), mj.xdd(t));
    w.step(0.001);
    // with feed-forward the hand reproduces the move, late by the transport delay
    const double td = w.time_s() - p.servo.command_delay_s;
    max_x_err = std::max(max_x_err, std::abs(w.hand_x_m() - mj.x(td)));
    max_a_err = std::max(max_a_err, std::abs(w.hand_xddot_m_s2() - mj.xdd(td - 0.0005)));
    max_dz = std::max(max_dz, std::abs(w.hand_z_m() - p.hand_height_m));
  }
  const double peak_a = 0.4 * 10.0 / std::sqrt(3.0);  // min-jerk peak acceleration
  std::printf(
      "min-jerk 0.4 m / 1 s: max |x err| %.3f mm, max |a err| %.3f m/s^2 (peak %.2f), "
      "max |dz| %.3f mm\n",
      max_x_err * 1e3, max_a_err, peak_a, max_dz * 1e3);
  EXPECT_LT(max_x_err, 1e-3);
  EXPECT_LT(max_a_err, 0.1 * peak_a);
  EXPECT_LT(max_dz, 1e-3);
}

TEST(Servo, SparseSetPointsAreExtrapolated) {
  // set points only every 20 ms, as in the paper, still give a smooth hand
  ArmParams p = arm_params(false);
  ArmWorld w(p);
  const MinJerk mj{0.0, 0.1, 0.5};
  w.reset(0.0);
  double max_x_err = 0.0;
  while (w.time_s() < 0.8) {
    const double t = w.time_s();
    w.command_hand(mj.x(t), mj.xd(t), mj.xdd(t));
    for (int i = 0; i < 20; ++i) {
      w.step(0.001);
      const double td = w.time_s() - p.servo.command_delay_s;
      max_x_err = std::max(max_x_err, std::abs(w.hand_x_m() - mj.x(td)));
    }
  }
  EXPECT_LT(max_x_err, 1e-3);
}

TEST(Kinematics, HandReachesTargetsAtFixedHeight) {
  ArmParams p = arm_params(false);
  p.servo.bandwidth_hz = 15.0;
  ArmWorld w(p);
  EXPECT_LT(w.hand_x_min_m(), -0.25);
  EXPECT_GT(w.hand_x_max_m(), 0.25);
  for (double x : {-0.2, -0.13, -0.05, 0.0, 0.07, 0.14, 0.2}) {
    // reset places the hand exactly by IK
    w.reset(x);
    EXPECT_NEAR(w.hand_x_m(), x, 1e-12);
    EXPECT_NEAR(w.hand_z_m(), p.hand_height_m, 1e-12);
    const auto m = w.marker_position(Marker::kHand);
    EXPECT_NEAR(m[0], x, 1e-12);
    EXPECT_NEAR(m[1], 0.0, 1e-12);
    EXPECT_NEAR(m[2], p.hand_height_m, 1e-12);
    // and the servo takes it to any other target and holds it there without sag
    w.reset(0.0);
    w.command_hand(x);
    w.step(1.0);
    EXPECT_NEAR(w.hand_x_m(), x, 1e-5) << "target " << x;
    EXPECT_NEAR(w.hand_z_m(), p.hand_height_m, 1e-5) << "target " << x;
    EXPECT_NEAR(w.hand_xdot_m_s(), 0.0, 1e-5);
  }
}

TEST(ArmWorld, MovesAndKeepsState) {
  ArmWorld a(arm_params(false));
  a.command_hand(0.05);
  a.step(0.5);
  const double x = a.hand_x_m();
  ArmWorld b(std::move(a));
  EXPECT_DOUBLE_EQ(b.hand_x_m(), x);
  b.step(1.0);
  EXPECT_NEAR(b.hand_x_m(), 0.05, 1e-4);
  ArmWorld c(arm_params(false));
  c = std::move(b);
  EXPECT_NEAR(c.time_s(), 1.5, 1e-12);
}

}  // namespace
}  // namespace vrl::physics
