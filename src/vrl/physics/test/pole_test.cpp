// The pole against pendulum facts and against the continuous form of eq. (1).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "helpers.h"
#include "vrl/physics/arm_world.h"

namespace vrl::physics {
namespace {

using testing::arm_params;
using testing::MinJerk;

constexpr double kPi = std::numbers::pi;

ArmParams undamped_pole() {
  ArmParams p = arm_params(true);
  p.pole.hinge_damping_Nms = 0.0;
  return p;
}

TEST(Pole, InvertedSmallAngleGrowsAtSqrtGOverL) {
  const ArmParams p = undamped_pole();
  ArmWorld w(p);
  const double theta0 = 0.01;
  w.reset(0.0, theta0);
  const double lambda = std::sqrt(w.gravity_m_s2() / p.pole.length_m);
  double max_rel = 0.0;
  while (w.time_s() < 0.6 - 1e-9) {
    w.step(0.001);
    const double expected = theta0 * std::cosh(lambda * w.time_s());
    max_rel = std::max(max_rel, std::abs(w.pole_theta_rad() / expected - 1.0));
  }
  const double lambda_fit = std::acosh(w.pole_theta_rad() / theta0) / w.time_s();
  std::printf("inverted pole: growth rate %.4f 1/s vs sqrt(g/l) %.4f, max rel error %.3f%%\n",
              lambda_fit, lambda, max_rel * 100);
  EXPECT_LT(max_rel, 0.02);
  EXPECT_NEAR(lambda_fit, lambda, 0.01 * lambda);
}

// period of small swings about the hanging position, from upward zero crossings
double hanging_period(ArmWorld& w, double amplitude, int periods) {
  w.reset(0.0, kPi - amplitude);
  std::vector<double> crossings;
  double prev = w.pole_theta_rad() - kPi;
  while (static_cast<int>(crossings.size()) <= periods && w.time_s() < 30.0) {
    w.step(0.001);
    const double cur = w.pole_theta_rad() - kPi;
    if (prev < 0.0 && cur >= 0.0) {
      crossings.push_back(w.time_s() - 0.001 * cur / (cur - prev));
    }
    prev = cur;
  }
  return (crossings.back() - crossings.front()) / periods;
}

TEST(Pole, HangingPeriodOfPointMassAndRod) {
  ArmParams p = undamped_pole();
  ArmWorld point(p);
  const double g = point.gravity_m_s2(), l = p.pole.length_m, m = p.pole.mass_kg;
  const double t_point = hanging_period(point, 0.02, 3);
  const double t_point_pred = 2 * kPi * std::sqrt(l / g);

  // a uniform rod of length 2 l: physical pendulum with I = m (2l)^2 / 12 about the centre
  p.pole.rod_inertia_kgm2 = m * 4 * l * l / 12;
  ArmWorld rod(p);
  const double t_rod = hanging_period(rod, 0.02, 3);
  const double t_rod_pred =
      2 * kPi * std::sqrt((p.pole.rod_inertia_kgm2 + m * l * l) / (m * g * l));
  std::printf("hanging period: point %.4f s (pred %.4f), rod %.4f s (pred %.4f)\n", t_point,
              t_point_pred, t_rod, t_rod_pred);
  EXPECT_NEAR(t_point, t_point_pred, 0.005 * t_point_pred);
  EXPECT_NEAR(t_rod, t_rod_pred, 0.005 * t_rod_pred);
}

TEST(Pole, UndampedSwingConservesEnergy) {
  ArmParams p = undamped_pole();
  p.servo.bandwidth_hz = 20.0;
  ArmWorld w(p);
  const double g = w.gravity_m_s2(), l = p.pole.length_m, m = p.pole.mass_kg;
  // released from horizontal, the swing passes the bottom fast and loads the hand hardest
  w.reset(0.0, kPi / 2);
  const auto energy = [&] {
    const double v = w.pole_theta_dot_rad_s();
    return 0.5 * m * l * l * v * v + m * g * l * std::cos(w.pole_theta_rad());
  };
  const double e0 = energy();
  double max_dev = 0.0;
  while (w.time_s() < 4.0) {
    w.step(0.001);
    max_dev = std::max(max_dev, std::abs(energy() - e0));
  }
  std::printf("undamped swing from horizontal: max |dE| / (m g l) = %.4f%%\n",
              100 * max_dev / (m * g * l));
  EXPECT_LT(max_dev, 0.01 * m * g * l);
}

TEST(Pole, DefaultDampingDecaysLikeAlpha1) {
  // eq. (1) loses alpha1 = 0.01 of thetadot per 0.02 s: c = 0.5 1/s, envelope exp(-c t / 2)
  ArmParams p = arm_params(true);
  ArmWorld w(p);
  w.reset(0.0, kPi - 0.05);
  std::vector<double> peak_t, peak_a;
  double prev2 = 0.0, prev1 = w.pole_theta_rad() - kPi;
  while (w.time_s() < 10.0) {
    w.step(0.001);
    const double cur = w.pole_theta_rad() - kPi;
    if (prev1 < prev2 && prev1 < cur) {  // minima of theta - pi: the swings toward -theta
      peak_t.push_back(w.time_s() - 0.001);
      peak_a.push_back(-prev1);
    }
    prev2 = prev1;
    prev1 = cur;
  }
  ASSERT_GE(peak_a.size(), 4u);
  const double c = 0.01 / 0.02;
  const double ratio = peak_a.back() / peak_a.front();
  const double ratio_pred = std::exp(-0.5 * c * (peak_t.back() - peak_t.front()));
  std::printf("damped hanging swing: amplitude ratio %.4f over %.2f s (pred %.4f)\n", ratio,
              peak_t.back() - peak_t.front(), ratio_pred);
  EXPECT_NEAR(ratio, ratio_pred, 0.02 * ratio_pred);
}

class CoulombFriction : public ::testing::TestWithParam<FrictionModel> {};

TEST_P(CoulombFriction, ShrinksTheSwingLinearly) {
  // a pendulum with friction torque F loses 2 F / (m g l) of amplitude every half swing
  ArmParams p = undamped_pole();
  p.pole.hinge_friction_Nm = 0.01;
  p.pole.friction_model = GetParam();
  ArmWorld w(p);
  const double g = w.gravity_m_s2(), l = p.pole.length_m, m = p.pole.mass_kg;
  const double a0 = 0.1;
  w.reset(0.0, kPi - a0);
  std::vector<double> extremes;
  double prev1 = w.pole_theta_rad() - kPi, prev2 = prev1;
  while (w.time_s() < 4.5 && extremes.size() < 4) {
    w.step(0.001);
    const double cur = w.pole_theta_rad() - kPi;
    if ((prev1 > prev2 && prev1 > cur) || (prev1 < prev2 && prev1 < cur)) {
      extremes.push_back(std::abs(prev1));
    }
    prev2 = prev1;
    prev1 = cur;
  }
  ASSERT_EQ(extremes.size(), 4u);
  const double loss = (a0 - extremes[3]) / 4;
  const double loss_pred = 2 * p.pole.hinge_friction_Nm / (m * g * l);
  std::printf("coulomb friction (%s): amplitude loss per half swing %.5f rad (pred %.5f)\n",
              std::string(to_string(GetParam())).c_str(), loss, loss_pred);
  EXPECT_NEAR(loss, loss_pred, 0.1 * loss_pred);
}

TEST_P(CoulombFriction, HoldsAPoleWhoseWeightIsBelowTheFriction) {
  // hanging at rest, turned a little off the vertical: gravity's torque m g l sin(a) is half the
  // friction F, so the constraint holds the pole (up to its softness), and the regularised
  // torque lets it creep towards the vertical at omega = v (m g l sin a) / F = v / 2
  ArmParams p = undamped_pole();
  p.pole.hinge_friction_Nm = 0.05;
  p.pole.friction_model = GetParam();
  p.pole.friction_velocity_rad_s = 1e-3;
  ArmWorld w(p);
  const double g = w.gravity_m_s2(), l = p.pole.length_m, m = p.pole.mass_kg;
  const double a = std::asin(0.5 * p.pole.hinge_friction_Nm / (m * g * l));
  w.reset(0.0, kPi - a);
  // the creep's speed over the second half second, after the arm has settled under the load
  while (w.time_s() < 0.5 - 1e-9) w.step(0.001);
  const double mid = w.pole_theta_rad();
  while (w.time_s() < 1.0 - 1e-9) w.step(0.001);
  const double creep = std::abs(w.pole_theta_rad() - mid) / 0.5;
  const double drift = std::abs(w.pole_theta_rad() - (kPi - a));
  std::printf("coulomb friction (%s): %.4f rad off the vertical, drift over 1 s %.3g rad, creep %.3g rad/s\n",
              std::string(to_string(GetParam())).c_str(), a, drift, creep);
  // without friction the pole would pass the vertical within a quarter period (0.47 s)
  EXPECT_LT(drift, 0.05 * a);
  if (GetParam() == FrictionModel::kTorque) {
    EXPECT_NEAR(creep, 0.5 * p.pole.friction_velocity_rad_s, 0.1 * 0.5 * p.pole.friction_velocity_rad_s);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, CoulombFriction,
                         ::testing::Values(FrictionModel::kConstraint, FrictionModel::kTorque),
                         [](const auto& test) { return std::string(to_string(test.param)); });

// theta_ddot = (g/l) sin(theta) + xddot cos(theta) / l - c theta_dot, by RK4 with xddot held
// constant over each physics timestep (the simulator's mean acceleration there)
struct PoleOde {
  double g, l, c;
  void advance(double& th, double& om, double xdd, double dt, int substeps) const {
    const double h = dt / substeps;
    const auto f = [&](double a, double b, double& da, double& db) {
      da = b;
      db = g / l * std::sin(a) + xdd * std::cos(a) / l - c * b;
    };
    for (int i = 0; i < substeps; ++i) {
      double k1a, k1b, k2a, k2b, k3a, k3b, k4a, k4b;
      f(th, om, k1a, k1b);
      f(th + 0.5 * h * k1a, om + 0.5 * h * k1b, k2a, k2b);
      f(th + 0.5 * h * k2a, om + 0.5 * h * k2b, k3a, k3b);
      f(th + h * k3a, om + h * k3b, k4a, k4b);
      th += h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
      om += h / 6 * (k1b + 2 * k2b + 2 * k3b + k4b);
    }
  }
};

// runs a min-jerk move with the pole and compares it with the continuous eq. (1)
struct Eq1Result {
  double max_theta = 0.0, max_acc = 0.0, max_err = 0.0, max_err_discrete = 0.0;
};

Eq1Result compare_with_eq1(const ArmParams& p, double duration) {
  ArmWorld w(p);
  const double theta0 = 0.02;
  w.reset(0.0, theta0);
  const MinJerk mj{0.0, -0.15, 0.6};  // moving toward -x first holds the pole back
  const PoleOde ode{w.gravity_m_s2(), p.pole.length_m, 0.01 / 0.02};
  const double h = p.timestep_s;
  const int per_step = static_cast<int>(std::lround(0.02 / h));
  Eq1Result r;
  double th = theta0, om = 0.0;
  // eq. (1) as the learner integrates it: semi-implicit Euler at 0.02 s
  double th1 = theta0, om1 = 0.0, acc_sum = 0.0;
  int n = 0;
  while (w.time_s() < duration - 1e-9) {
    const double t = w.time_s();
    w.command_hand(mj.x(t), mj.xd(t), mj.xdd(t));
    w.step(h);
    ode.advance(th, om, w.hand_xddot_m_s2(), h, 10);
    r.max_err = std::max(r.max_err, std::abs(w.pole_theta_rad() - th));
    r.max_theta = std::max(r.max_theta, std::abs(w.pole_theta_rad()));
    r.max_acc = std::max(r.max_acc, std::abs(w.hand_xddot_m_s2()));
    acc_sum += w.hand_xddot_m_s2();
    if (++n == per_step) {
      const double xdd = acc_sum / n;  // mean acceleration over the 0.02 s step
      om1 = (1 - 0.01) * om1 + ode.g * 0.02 / ode.l * (std::sin(th1) + xdd * std::cos(th1) / ode.g);
      th1 += 0.02 * om1;
      r.max_err_discrete = std::max(r.max_err_discrete, std::abs(w.pole_theta_rad() - th1));
      n = 0;
      acc_sum = 0.0;
    }
  }
  return r;
}

TEST(Pole, AgreesWithContinuousEquationOne) {
  // a stiff servo and a fine step keep the hand level and the integration error small
  ArmParams p = arm_params(true);  // damping equivalent to alpha1 = 0.01
  p.servo.bandwidth_hz = 20.0;
  p.timestep_s = 0.0005;
  const Eq1Result r = compare_with_eq1(p, 1.0);
  std::printf(
      "eq. (1) check, stiff servo, 1 s: max |theta| %.4f rad, peak |xddot| %.2f m/s^2, "
      "max |sim - continuous| %.2e rad, max |sim - discrete eq.1 @20ms| %.2e rad\n",
      r.max_theta, r.max_acc, r.max_err, r.max_err_discrete);
  EXPECT_GT(r.max_acc, 1.0);
  EXPECT_LT(r.max_err, 0.005 * r.max_theta);

  // the default servo gives a little more hand compliance; the pole still follows eq. (1)
  const Eq1Result d = compare_with_eq1(arm_params(true), 1.0);
  std::printf(
      "eq. (1) check, default servo, 1 s: max |theta| %.4f rad, "
      "max |sim - continuous| %.2e rad, max |sim - discrete eq.1 @20ms| %.2e rad\n",
      d.max_theta, d.max_err, d.max_err_discrete);
  EXPECT_LT(d.max_err, 0.005 * d.max_theta);
}

TEST(Pole, PositiveHandAccelerationIncreasesTheta) {
  for (double dir : {1.0, -1.0}) {
    ArmParams p = arm_params(true);
    ArmWorld w(p);
    w.reset(0.0, 0.0);
    const MinJerk mj{0.0, 0.1 * dir, 0.5};
    while (w.time_s() < p.servo.command_delay_s + 0.1) {
      const double t = w.time_s();
      w.command_hand(mj.x(t), mj.xd(t), mj.xdd(t));
      w.step(0.001);
    }
    EXPECT_GT(dir * w.hand_xddot_m_s2(), 0.5);
    EXPECT_GT(dir * w.pole_theta_rad(), 1e-3);
    EXPECT_GT(dir * w.pole_theta_dot_rad_s(), 0.0);
  }
}

TEST(Pole, MarkersShowTheAngle) {
  ArmParams p = arm_params(true);
  ArmWorld w(p);
  for (double theta : {0.0, 0.3, -0.7, 2.5}) {
    w.reset(0.1, theta);
    w.step(0.05);
    const auto hand = w.marker_position(Marker::kHand);
    const auto tip = w.marker_position(Marker::kPoleTip);
    const double th = w.pole_theta_rad();
    const double l = p.pole.length_m;
    // theta > 0 puts the tip on the -x side of the hand
    EXPECT_NEAR(tip[0] - hand[0], -l * std::sin(th), 1e-9);
    EXPECT_NEAR(tip[1] - hand[1], 0.0, 1e-12);
    EXPECT_NEAR(tip[2] - hand[2], l * std::cos(th), 1e-9);
    EXPECT_NEAR(hand[0], w.hand_x_m(), 1e-12);
  }
  ArmWorld bare(arm_params(false));
  EXPECT_FALSE(bare.has_pole());
  EXPECT_TRUE(w.has_pole());
  EXPECT_EQ(bare.pole_theta_rad(), 0.0);
}

}  // namespace
}  // namespace vrl::physics
