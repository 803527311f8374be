#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "vrl/core/check.h"
#include "vrl/core/rng.h"
#include "vrl/devices/estimator.h"
#include "vrl/devices/input_device.h"

namespace vrl::devices {
namespace {

TEST(HandFitEstimator, VelocityOfANoisySineWithinBoundAndLittleLag) {
  // x = A sin(w t) at 1 kHz with the haptic device's default noise and resolution
  SimHapticDevice dev(HapticParams{});
  dev.configure();
  dev.activate();
  HandFitEstimator fit(HandFitParams{}, 1000.0);
  core::Rng rng(4);
  const double A = 0.02, w = 2 * M_PI * 2.0;
  double worst = 0, sum2 = 0;
  int n = 0;
  for (int k = 1; k <= 3000; ++k) {
    const double t = 1e-3 * k;
    dev.sample(t, A * std::sin(w * t), 0, 0, rng);
    fit.update(dev.latest(t));
    if (k > 100 && k % 20 == 0) {
      const auto e = fit.estimate(t);
      ASSERT_TRUE(e.valid);
      // the fit's slope is the velocity about window/2 + latency ago
      const double err = e.x_dot_m_s - A * w * std::cos(w * (t - 0.006));
      worst = std::max(worst, std::abs(err));
      sum2 += err * err;
      ++n;
    }
  }
  // noise 2e-5 m over 10 readings: slope std ~2.3 mm/s; curvature adds a little
  EXPECT_LT(std::sqrt(sum2 / n), 0.004);
  EXPECT_LT(worst, 0.012);
}

TEST(HandFitEstimator, StaleWithoutReadings) {
  HandFitEstimator fit(HandFitParams{}, 1000.0);
  for (int k = 1; k <= 20; ++k) fit.update({1e-3 * k, static_cast<std::uint64_t>(k), 0.0, 0, 0, true});
  EXPECT_TRUE(fit.estimate(0.02).valid);
  EXPECT_FALSE(fit.estimate(0.2).valid);  // 180 ms without a reading > timeout 0.1 s
}

TEST(HandFitEstimator, RejectsBadParams) {
  HandFitParams p;
  p.window_s = 0;
  EXPECT_THAT([&] { HandFitEstimator f(p, 1000.0); },
              ::testing::ThrowsMessage<core::InputError>(::testing::HasSubstr("hand_fit.window_s must be > 0")));
}

}  // namespace
}  // namespace vrl::devices
