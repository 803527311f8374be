// The MuJoCo-free servo model against the MuJoCo arm it mirrors: same set points in, the same
// hand out, up to what the model leaves out (joint-space inertia away from home, Coriolis
// forces, the pole's reaction).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "helpers.h"
#include "vrl/core/rng.h"
#include "vrl/physics/arm_world.h"
#include "vrl/physics/servo_model.h"

namespace vrl::physics {
namespace {

using testing::arm_params;
using testing::MinJerk;

constexpr double kControlDt = 0.02;
constexpr int kSteps = 20;

// set points as the environments send them: a rest-to-rest minimum-jerk move of a random
// length every 0.1 s, sampled every 20 ms, with the velocity that reaches the next sample
std::vector<HandCommand> random_moves(double seconds, double max_move_m, std::uint64_t seed) {
  core::Rng rng(seed);
  const int periods = static_cast<int>(std::lround(seconds / kControlDt));
  std::vector<double> x(static_cast<std::size_t>(periods + 1));
  MinJerk move{0.0, 0.0, 0.1};
  double t0 = 0.0;
  for (int i = 0; i <= periods; ++i) {
    const double t = i * kControlDt;
    if (t >= t0 + 0.1 - 1e-9) {
      const double target = std::clamp(move.x1 + max_move_m * (2.0 * rng.uniform() - 1.0), -0.15, 0.15);
      move = MinJerk{move.x1, target, 0.1};
      t0 = t;
    }
    x[static_cast<std::size_t>(i)] = move.x(t - t0);
  }
  std::vector<HandCommand> c(static_cast<std::size_t>(periods));
  for (std::size_t i = 0; i < c.size(); ++i) c[i] = {x[i], (x[i + 1] - x[i]) / kControlDt, 0.0};
  return c;
}

std::vector<double> mujoco_hand(const ArmParams& p, const std::vector<HandCommand>& commands) {
  ArmWorld w(p);
  w.reset(commands.front().x_m);
  std::vector<double> out;
  for (const auto& c : commands) {
    w.command_hand(c.x_m, c.xdot_m_s, c.xddot_m_s2);
    w.step(kControlDt);
    out.push_back(w.hand_x_m());
  }
  return out;
}

struct Comparison {
  double rms_diff_m = 0.0;    // model against MuJoCo
  double rms_servo_m = 0.0;   // MuJoCo hand against the set point it was sent: what the servo shapes
};

// `model_servo` is the model's; MuJoCo runs p.servo
Comparison compare(const ArmParams& p, const ServoParams& model_servo, const std::vector<HandCommand>& commands) {
  const auto mj = mujoco_hand(p, commands);
  std::vector<double> model;
  simulate_servo_hand(model_servo, {p.timestep_s, kSteps, p.home_x_m}, commands.front().x_m, commands, model);
  EXPECT_EQ(model.size(), mj.size() * kSteps);
  double d2 = 0.0, s2 = 0.0;
  for (std::size_t i = 0; i < mj.size(); ++i) {
    const double m = model[(i + 1) * kSteps - 1];  // the end of period i
    d2 += (m - mj[i]) * (m - mj[i]);
    const double next = i + 1 < commands.size() ? commands[i + 1].x_m : commands[i].x_m;
    s2 += (mj[i] - next) * (mj[i] - next);
  }
  const double n = static_cast<double>(mj.size());
  return {std::sqrt(d2 / n), std::sqrt(s2 / n)};
}

struct ModelCase {
  const char* name;
  double bandwidth_hz, zeta, delay_s, feedforward, extrapolate_s, gain_error;
  bool pole;
};

void PrintTo(const ModelCase& c, std::ostream* os) { *os << c.name; }

class ServoModel : public ::testing::TestWithParam<ModelCase> {};

TEST_P(ServoModel, ReproducesTheMujocoHand) {
  const ModelCase c = GetParam();
  ArmParams p = arm_params(c.pole);
  p.servo = {c.bandwidth_hz, c.zeta, c.delay_s, c.gain_error, c.feedforward, c.extrapolate_s};
  // moves up to the learner's largest (learner.u_max_m = 2 cm per 0.1 s decision)
  const auto commands = random_moves(6.0, 0.02, 7);
  const Comparison r = compare(p, p.servo, commands);
  std::printf("%s: model - MuJoCo RMS %.2f um, hand - set point RMS %.2f um (%.1f %%)\n", c.name,
              r.rms_diff_m * 1e6, r.rms_servo_m * 1e6, 100.0 * r.rms_diff_m / r.rms_servo_m);
  // The model leaves out the Coriolis forces ArmWorld does not compensate (its error grows with
  // the square of the move: 2 % of the servo's shaping at 1 cm moves, 9 % at 8 cm for the
  // stiff servo) and the pole's reaction on the hand (about 5 % at any size).
  EXPECT_GT(r.rms_servo_m, 2e-5);
  EXPECT_LT(r.rms_diff_m, (c.pole ? 0.08 : 0.05) * r.rms_servo_m);
  // and the comparison sees a servo 10 % off, or a delay one step off (less clearly with the
  // pole, whose reaction the model leaves out)
  const double sees = c.pole ? 1.4 : 2.0;
  ServoParams off = p.servo;
  off.bandwidth_hz *= 1.1;
  EXPECT_GT(compare(p, off, commands).rms_diff_m, sees * r.rms_diff_m) << "bandwidth 10 % off";
  off = p.servo;
  off.command_delay_s += p.timestep_s;
  EXPECT_GT(compare(p, off, commands).rms_diff_m, sees * r.rms_diff_m) << "delay one step off";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ServoModel,
    ::testing::Values(ModelCase{"stiff", 30.0, 0.8, 0.0, 1.0, 0.02, 0.0, false},
                      ModelCase{"soft_late", 12.0, 0.6, 0.008, 1.0, 0.02, 0.0, false},
                      ModelCase{"laggy", 6.0, 0.8, 0.016, 1.0, 0.02, 0.0, false},
                      ModelCase{"half_feedforward", 12.0, 0.6, 0.003, 0.5, 0.01, 0.02, false},
                      ModelCase{"with_pole", 12.0, 0.6, 0.008, 1.0, 0.02, 0.0, true}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

// the delay is whole physics steps, as in ArmWorld: nothing moves before it, both move after
TEST(ServoModel, DelayIsWholeSteps) {
  ServoParams s;
  s.bandwidth_hz = 20.0;
  s.command_delay_s = 0.007;
  std::vector<double> x;
  // one step per period
  simulate_servo_hand(s, {0.001, 1, 0.0}, 0.0, std::vector<HandCommand>(12, HandCommand{0.01, 0, 0}), x);
  ASSERT_EQ(x.size(), 12U);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(x[static_cast<std::size_t>(i)], 0.0) << i;
  EXPECT_GT(x[7], 0.0);
}

}  // namespace
}  // namespace vrl::physics
