#include "vrl/devices/estimator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/units.h"

namespace vrl::devices {
namespace {

using core::InputError;
using core::kPi;
using core::rad_to_deg;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kPole = 0.5;    // pole length in the tests (m)
constexpr double kHingeZ = 0.8;  // hinge height (m)

// true marker positions for a pendulum at angle theta with the hinge at x
std::array<std::array<double, 3>, 2> markers_for(double theta, double x) {
  return {{{x, 0.0, kHingeZ}, {x - kPole * std::sin(theta), 0.0, kHingeZ + kPole * std::cos(theta)}}};
}

TrackerFrame exact_frame(double t, std::uint64_t seq, double theta, double x) {
  const auto m = markers_for(theta, x);
  TrackerFrame f;
  f.t_s = t;
  f.seq = seq;
  for (std::size_t i = 0; i < 2; ++i) f.markers[i] = {m[i][0], m[i][1], m[i][2], true};
  return f;
}

// ---------------------------------------------------------------------------------------
// params

TEST(EstimatorParams, BadValuesNameTheField) {
  HandEstimatorParams h;
  h.timeout_s = 0;
  EXPECT_THAT([&] { validate(h); },
              ThrowsMessage<InputError>(HasSubstr("hand_estimator.timeout_s must be > 0 (got 0)")));
  h = {};
  h.velocity_smoothing = 1;
  EXPECT_THAT([&] { HandEstimator e(h); },
              ThrowsMessage<InputError>(
                  HasSubstr("hand_estimator.velocity_smoothing must be in [0, 1) (got 1)")));
  h = {};
  h.accel_smoothing = -0.1;
  EXPECT_THAT([&] { validate(h); },
              ThrowsMessage<InputError>(HasSubstr("hand_estimator.accel_smoothing")));

  PendulumEstimatorParams p;
  p.window_frames = 1;
  EXPECT_THAT([&] { PendulumEstimator e(p); },
              ThrowsMessage<InputError>(
                  HasSubstr("pendulum_estimator.window_frames must be in [2, 10000] (got 1)")));
  p = {};
  p.max_missing_frames = -1;
  EXPECT_THAT([&] { validate(p); },
              ThrowsMessage<InputError>(
                  HasSubstr("pendulum_estimator.max_missing_frames must be >= 0 (got -1)")));
  p = {};
  p.max_extrapolation_s = 0;
  EXPECT_THAT([&] { validate(p); }, ThrowsMessage<InputError>(HasSubstr(
                                        "pendulum_estimator.max_extrapolation_s must be > 0")));
  EXPECT_NO_THROW(validate(HandEstimatorParams{}));
  EXPECT_NO_THROW(validate(PendulumEstimatorParams{}));
}

TEST(EstimatorParams, AllDeviceParamsRoundTripThroughToml) {
  HapticParams hp;
  hp.rate_hz = 500;
  TrackerParams tp;
  tp.dropout_prob = 0.05;
  HandEstimatorParams ep;
  ep.timeout_s = 0.2;
  PendulumEstimatorParams pp;
  pp.window_frames = 12;
  core::TomlWriter w;
  visit(w, hp);
  visit(w, tp);
  visit(w, ep);
  visit(w, pp);
  HapticParams hq;
  TrackerParams tq;
  HandEstimatorParams eq;
  PendulumEstimatorParams pq;
  core::TomlReader r(w.table(), "test.toml");
  visit(r, hq);
  visit(r, tq);
  visit(r, eq);
  visit(r, pq);
  EXPECT_NO_THROW(r.reject_unknown_keys());
  EXPECT_EQ(hq.rate_hz, 500);
  EXPECT_EQ(tq.dropout_prob, 0.05);
  EXPECT_EQ(eq.timeout_s, 0.2);
  EXPECT_EQ(pq.window_frames, 12);
}

// ---------------------------------------------------------------------------------------
// hand estimator

TEST(HandEstimator, BackwardDifferencesHaveTheDocumentedDelay) {
  // constant acceleration without noise: x_dot is the velocity dt/2 earlier, x_ddot is exact
  HandEstimatorParams hp;
  hp.accel_smoothing = 0;
  HandEstimator est(hp);
  const double a = 1.5, v0 = -0.2, dt = 0.02;
  for (int k = 0; k < 20; ++k) {
    const double t = k * dt;
    est.update(t, v0 * t + 0.5 * a * t * t, true);
    const HandEstimate e = est.estimate(t);
    EXPECT_EQ(e.valid, k >= 2);
    if (k >= 1) {
      EXPECT_NEAR(e.x_dot_m_s, v0 + a * (t - dt / 2), 1e-9);
    }
    if (k >= 2) {
      EXPECT_NEAR(e.x_ddot_m_s2, a, 1e-9);
    }
  }
}

TEST(HandEstimator, SmoothingAddsTheDocumentedLag) {
  // a first-order low-pass delays a ramp by s / (1 - s) steps once settled
  HandEstimatorParams hp;
  hp.velocity_smoothing = 0.5;
  hp.accel_smoothing = 0.5;
  HandEstimator est(hp);
  const double a = 2.0, dt = 0.02;
  double t = 0;
  for (int k = 0; k < 100; ++k) {
    t = k * dt;
    est.update(t, 0.5 * a * t * t, true);
  }
  const HandEstimate e = est.estimate(t);
  EXPECT_NEAR(e.x_dot_m_s, a * (t - dt / 2 - dt * 0.5 / (1 - 0.5)), 1e-9);
  EXPECT_NEAR(e.x_ddot_m_s2, a, 1e-9);
}

TEST(HandEstimator, TracksANoisyDeviceOnAKnownTrajectory) {
  // x(t) = 0.05 sin(2 pi 0.3 t), default haptic device, physics 1 ms, control 20 ms
  SimHapticDevice dev(HapticParams{});
  dev.configure();
  dev.activate();
  HandEstimator est(HandEstimatorParams{});
  core::Rng rng(21);
  const double w = 2 * kPi * 0.3, amp = 0.05;
  double ex = 0, ev = 0, ea = 0;
  for (int i = 0; i <= 30000; ++i) {
    const double t = i * 0.001;
    dev.sample(t, amp * std::sin(w * t), 0.0, 0.0, rng);
    if (i % 20 != 0) continue;
    est.update(t, dev.latest(t));
    const HandEstimate e = est.estimate(t);
    if (t < 1.0) continue;
    ASSERT_TRUE(e.valid);
    ASSERT_FALSE(est.stale());
    ex = std::max(ex, std::abs(e.x_m - amp * std::sin(w * t)));
    ev = std::max(ev, std::abs(e.x_dot_m_s - amp * w * std::cos(w * t)));
    ea = std::max(ea, std::abs(e.x_ddot_m_s2 + amp * w * w * std::sin(w * t)));
  }
  std::printf("hand estimator max error: x %.3g m, x_dot %.3g m/s, x_ddot %.3g m/s^2\n", ex, ev,
              ea);
  // x_ddot is noise-dominated on this slow path (amplitude 0.18 m/s^2): see the header
  EXPECT_LT(ex, 2e-4);
  EXPECT_LT(ev, 0.01);
  EXPECT_LT(ea, 0.3);
}

TEST(HandEstimator, StaleAfterTheTimeout) {
  HandEstimator est(HandEstimatorParams{});  // timeout 0.1 s
  EXPECT_TRUE(est.stale());
  for (int k = 0; k <= 10; ++k) est.update(k * 0.02, 0.01 * k, true);
  EXPECT_FALSE(est.stale());
  // the last valid reading is at 0.2 s; readings stop
  for (int k = 11; k <= 15; ++k) {
    est.update(k * 0.02, 0.0, false);
    EXPECT_FALSE(est.stale()) << k;  // 0.1 s after the last reading is not yet stale
  }
  est.update(0.3 + 1e-6, 0.0, false);
  EXPECT_TRUE(est.stale());
  EXPECT_FALSE(est.estimate(0.31).valid);
  // a reading after the gap restarts the history instead of making a velocity of the gap
  est.update(0.32, 0.5, true);
  EXPECT_FALSE(est.stale());
  EXPECT_EQ(est.history(), 1);
  EXPECT_EQ(est.estimate(0.32).x_dot_m_s, 0.0);
  EXPECT_FALSE(est.estimate(0.32).valid);
}

TEST(HandEstimator, RepeatedDeviceReadingCountsAsMissing) {
  HandEstimator est(HandEstimatorParams{});
  DeviceReading r{0.0, 1, 0.1, 0.0, 0.0, true};
  est.update(0.001, r);
  for (int k = 1; k <= 6; ++k) est.update(0.001 + 0.02 * k, r);  // stuck at seq 1
  EXPECT_TRUE(est.stale());
}

// ---------------------------------------------------------------------------------------
// pendulum estimator

TEST(PendulumEstimator, AngleConventionMatchesTheSimulator) {
  PendulumEstimator est(PendulumEstimatorParams{});
  // pole top at -x of the hinge: theta > 0
  for (int k = 0; k < 8; ++k) est.update(exact_frame(k * 0.005, k + 1, 0.3, 0.1));
  const PendulumEstimate e = est.estimate(0.035);
  EXPECT_TRUE(e.valid);
  EXPECT_NEAR(e.theta_rad, 0.3, 1e-12);
  EXPECT_NEAR(e.x_m, 0.1, 1e-12);
  EXPECT_NEAR(e.theta_dot_rad_s, 0.0, 1e-9);
  EXPECT_LT(markers_for(0.3, 0.1)[1][0], 0.1);
}

TEST(PendulumEstimator, LinearMotionIsExactAndExtrapolated) {
  PendulumEstimator est(PendulumEstimatorParams{});
  for (int k = 0; k < 20; ++k) {
    const double t = k * 0.005;
    est.update(exact_frame(t, k + 1, 0.1 + 0.4 * t, -0.02 + 0.3 * t));
  }
  const double now = 0.095 + 0.012;  // newest frame plus a latency
  const PendulumEstimate e = est.estimate(now);
  EXPECT_NEAR(e.theta_rad, 0.1 + 0.4 * now, 1e-9);
  EXPECT_NEAR(e.theta_dot_rad_s, 0.4, 1e-9);
  EXPECT_NEAR(e.x_m, -0.02 + 0.3 * now, 1e-9);
  EXPECT_NEAR(e.x_dot_m_s, 0.3, 1e-9);
}

TEST(PendulumEstimator, RotationThroughPiIsContinuous) {
  PendulumEstimator est(PendulumEstimatorParams{});
  const double rate = 3.0;  // rad/s, crosses +pi at t ~ 0.38 s
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.005;
    est.update(exact_frame(t, k + 1, 2.0 + rate * t, 0.0));
    if (k < 8) continue;
    const PendulumEstimate e = est.estimate(t);
    EXPECT_NEAR(e.theta_dot_rad_s, rate, 1e-6) << t;
    EXPECT_NEAR(std::remainder(e.theta_rad - (2.0 + rate * t), 2 * kPi), 0.0, 1e-6);
    EXPECT_LE(std::abs(e.theta_rad), kPi);
  }
}

TEST(PendulumEstimator, TracksTheTrackerOnAKnownTrajectory) {
  // theta(t) = 0.05 sin(2 pi 0.5 t), x(t) = 0.05 sin(2 pi 0.3 t), default tracker
  // (1e-4 m noise, 10 ms latency, 1 % dropout), 0.5 m pole, estimates at the 20 ms control step
  const double wt = 2 * kPi * 0.5, wx = 2 * kPi * 0.3, amp = 0.05;
  SimTracker tr(TrackerParams{});
  tr.configure();
  tr.activate();
  PendulumEstimator est(PendulumEstimatorParams{});
  core::Rng rng(31);
  double eth = 0, ethd = 0, ex = 0, exd = 0, sth = 0, sthd = 0;
  int n = 0;
  for (int i = 0; i <= 60000; ++i) {
    const double t = i * 0.001;
    tr.sample(t, markers_for(amp * std::sin(wt * t), amp * std::sin(wx * t)), rng);
    if (i % 20 != 0) continue;
    TrackerFrame f;
    while (tr.poll(t, f)) est.update(f);
    if (t < 1.0) continue;
    const PendulumEstimate e = est.estimate(t);
    ASSERT_TRUE(e.valid) << t;
    const double d_th = e.theta_rad - amp * std::sin(wt * t);
    const double d_thd = e.theta_dot_rad_s - amp * wt * std::cos(wt * t);
    eth = std::max(eth, std::abs(d_th));
    ethd = std::max(ethd, std::abs(d_thd));
    ex = std::max(ex, std::abs(e.x_m - amp * std::sin(wx * t)));
    exd = std::max(exd, std::abs(e.x_dot_m_s - amp * wx * std::cos(wx * t)));
    sth += d_th * d_th;
    sthd += d_thd * d_thd;
    ++n;
  }
  std::printf(
      "pendulum estimator max error: theta %.3g deg (rms %.3g), theta_dot %.3g rad/s (rms %.3g), "
      "x %.3g m, x_dot %.3g m/s; missing frames %llu of %llu\n",
      rad_to_deg(eth), rad_to_deg(std::sqrt(sth / n)), ethd, std::sqrt(sthd / n), ex, exd,
      static_cast<unsigned long long>(est.total_missing_frames()),
      static_cast<unsigned long long>(est.frames()));
  // bounds hold with margin over seeds 1..8 (max theta_dot error 0.037..0.049 rad/s)
  EXPECT_LT(rad_to_deg(eth), 0.5);
  EXPECT_LT(rad_to_deg(std::sqrt(sth / n)), 0.05);
  EXPECT_LT(ethd, 0.07);
  EXPECT_LT(std::sqrt(sthd / n), 0.02);
  EXPECT_LT(ex, 6e-4);
  EXPECT_LT(exd, 0.025);
}

TEST(PendulumEstimator, DropoutsArePredictedAndCountedThenStale) {
  PendulumEstimatorParams pp;  // window 8, stale after more than 10 missing frames
  PendulumEstimator est(pp);
  std::uint64_t seq = 0;
  double t = 0;
  for (int k = 0; k < 10; ++k, t += 0.005) est.update(exact_frame(t, ++seq, 0.5 * t, 0.0));
  const double t_last = t - 0.005;
  for (int k = 1; k <= 11; ++k, t += 0.005) {
    TrackerFrame f = exact_frame(t, ++seq, 0.5 * t, 0.0);
    f.markers[k % 2].visible = false;  // either marker
    est.update(f);
    EXPECT_EQ(est.missing_frames(), static_cast<std::uint64_t>(k));
    EXPECT_EQ(est.stale(), k > pp.max_missing_frames) << k;
    const PendulumEstimate e = est.estimate(t);
    // the prediction continues the last fit
    EXPECT_NEAR(e.theta_rad, 0.5 * t, 1e-9);
    EXPECT_NEAR(e.theta_dot_rad_s, 0.5, 1e-9);
    EXPECT_EQ(e.valid, !est.stale());
  }
  EXPECT_NEAR(t - t_last, 12 * 0.005, 1e-12);
  EXPECT_EQ(est.total_missing_frames(), 11u);
  // recovery restarts the window: valid again after window_frames good frames
  for (int k = 0; k < pp.window_frames; ++k, t += 0.005) {
    est.update(exact_frame(t, ++seq, 1.0, 0.0));
    EXPECT_FALSE(est.stale());
    EXPECT_EQ(est.estimate(t).valid, k == pp.window_frames - 1) << k;
  }
  EXPECT_NEAR(est.estimate(t).theta_rad, 1.0, 1e-12);
  EXPECT_EQ(est.missing_frames(), 0u);
}

TEST(PendulumEstimator, InvalidWhenFramesStopArriving) {
  PendulumEstimator est(PendulumEstimatorParams{});  // max_extrapolation_s 0.1
  for (int k = 0; k < 8; ++k) est.update(exact_frame(k * 0.005, k + 1, 0.0, 0.0));
  EXPECT_TRUE(est.estimate(0.035 + 0.1).valid);
  EXPECT_FALSE(est.estimate(0.035 + 0.1 + 1e-6).valid);
}

// a tip marker on the hand, or one that wanders along the pole, is no pole (issue 22 item 9):
// those frames are left out and counted, and the estimate keeps to the good ones
TEST(PendulumEstimator, MarkersThatNoRigidPoleShowsAreCountedAndLeftOut) {
  PendulumEstimator est(PendulumEstimatorParams{});
  std::uint64_t seq = 0;
  double t = 0;
  for (int k = 0; k < 8; ++k, t += 0.005) est.update(exact_frame(t, ++seq, 0.2, 0.0));
  EXPECT_EQ(est.implausible_frames(), 0u);
  EXPECT_NEAR(est.reference_distance_m(), kPole, 1e-12);
  // the tip marker on the hand (its noise only), then 15 % further out than the first frame
  TrackerFrame on_hand = exact_frame(t, ++seq, 0.2, 0.0);
  on_hand.markers[kTipMarker] = {1e-4, 0.0, kHingeZ - 1e-4, true};
  est.update(on_hand);
  t += 0.005;
  EXPECT_EQ(est.implausible_frames(), 1u);
  EXPECT_NEAR(est.implausible_distance_m(), std::sqrt(2.0) * 1e-4, 1e-12);
  TrackerFrame longer = exact_frame(t, ++seq, 0.2, 0.0);
  longer.markers[kTipMarker].z_m = kHingeZ + 1.15 * (longer.markers[kTipMarker].z_m - kHingeZ);
  longer.markers[kTipMarker].x_m *= 1.15;
  est.update(longer);
  t += 0.005;
  EXPECT_EQ(est.implausible_frames(), 2u);
  EXPECT_NEAR(est.estimate(t).theta_rad, 0.2, 1e-9);
  // 5 % is within a rigid pole's tolerance; a new trial forgets the count
  TrackerFrame close = exact_frame(t, ++seq, 0.2, 0.0);
  close.markers[kTipMarker].z_m = kHingeZ + 1.05 * (close.markers[kTipMarker].z_m - kHingeZ);
  close.markers[kTipMarker].x_m *= 1.05;
  est.update(close);
  EXPECT_EQ(est.implausible_frames(), 2u);
  est.reset();
  EXPECT_EQ(est.implausible_frames(), 0u);
  EXPECT_EQ(est.reference_distance_m(), 0.0);
  // a first frame with the tip on the hand never becomes the reference
  est.update(on_hand);
  EXPECT_EQ(est.implausible_frames(), 1u);
  EXPECT_EQ(est.reference_distance_m(), 0.0);
}

}  // namespace
}  // namespace vrl::devices
