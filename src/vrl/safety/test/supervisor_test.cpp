// The supervisor's checks of the arm's measurement and its stops, against an ideal arm.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "vrl/core/check.h"
#include "vrl/safety/supervisor.h"

namespace vrl::safety {
namespace {

// an arm that counts its stops
class CountingArm final : public robot::Arm {
 public:
  void configure() override { life.configure(); }
  void activate(double) override { life.activate(); }
  void deactivate() override {
    ++deactivations;
    life.deactivate();
  }
  void estop(std::string_view reason) override {
    ++estops;
    life.estop(reason);
  }
  core::Lifecycle state() const override { return life.state(); }
  std::string_view error() const override { return life.error(); }
  void command(const robot::SetPoint&) override {}
  robot::HandMeasurement measure() const override { return {}; }
  core::LifecycleState life;
  int deactivations = 0;
  int estops = 0;
};

robot::HandMeasurement hand(double t_s, double x_m) { return {t_s, {x_m, 0.0, 0.0}, true}; }

TEST(Supervisor, AGoodMeasurementPasses) {
  CountingArm arm;
  Supervisor s{SafetyParams{}};
  s.add("arm", arm);
  EXPECT_TRUE(s.check_arm(hand(1.0, 0.01), 1.0, 0.012, false));
  EXPECT_TRUE(s.stop_reason().empty());
  EXPECT_EQ(arm.estops, 0);
}

struct Bad {
  robot::HandMeasurement m;
  bool warmup;
  const char* words;
};

TEST(Supervisor, EachBadMeasurementLatchesAStopNamingIt) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Bad cases[] = {
      {{1.0, {0.0, 0.0, 0.0}, false}, false, "not valid"},
      {hand(1.0, nan), false, "not finite"},
      {hand(1.0, nan), true, "not finite"},
      {hand(1.0, 0.31), false, "outside the workspace"},
      {hand(1.0, -0.4), true, "outside the workspace"},
      {hand(0.9, 0.0), false, "stale"},
      {hand(1.2, 0.0), false, "not the trial's"},
      {hand(1.0, 0.07), false, "tracking error 0.0700 m"},
  };
  for (const auto& c : cases) {
    CountingArm arm;
    Supervisor s{SafetyParams{}};
    s.add("arm", arm);
    EXPECT_FALSE(s.check_arm(c.m, 1.0, 0.0, c.warmup)) << c.words;
    EXPECT_NE(std::string(s.stop_reason()).find(c.words), std::string::npos) << s.stop_reason();
    EXPECT_EQ(arm.estops, 1) << c.words;
    EXPECT_EQ(arm.state(), core::Lifecycle::kEstopped);
  }
}

TEST(Supervisor, TheWarmUpChecksNeitherAgeNorTracking) {
  CountingArm arm;
  Supervisor s{SafetyParams{}};
  s.add("arm", arm);
  // the held arm keeps its own clock, and its set point is its home
  EXPECT_TRUE(s.check_arm(hand(0.0, 0.02), -0.08, 0.0, true));
}

TEST(Supervisor, EveryPieceIsStoppedOnceAndTheFirstReasonIsKept) {
  CountingArm arm, other;
  Supervisor s{SafetyParams{}};
  s.add("arm", arm);
  s.add("plant");
  s.add("second arm", other);
  s.safety_stop("first", 0);
  s.safety_stop("second");
  s.estop_all("third");
  s.deactivate_all();
  EXPECT_EQ(s.stop_reason(), "first");
  EXPECT_EQ(arm.estops, 1);
  EXPECT_EQ(other.estops, 1);
  EXPECT_EQ(arm.deactivations, 0);
  EXPECT_EQ(arm.error(), "first");
  // a latched stop is not cleared by a new trial
  s.begin_trial();
  s.estop_all("again");
  EXPECT_EQ(arm.estops, 1);
}

TEST(Supervisor, ANormalEndDeactivatesOnceAndANewTrialArmsItAgain) {
  CountingArm arm;
  Supervisor s{SafetyParams{}};
  s.add("arm", arm);
  s.deactivate_all();
  s.deactivate_all();
  s.estop_all("after the end");
  EXPECT_EQ(arm.deactivations, 1);
  EXPECT_EQ(arm.estops, 0);
  s.begin_trial();
  s.estop_all("a fault");
  EXPECT_EQ(arm.estops, 1);
  EXPECT_TRUE(s.stop_reason().empty());  // a fault of the run, not a safety stop
}

TEST(CallMonitor, NamesTheCallInProgressAndRefusesCallsOnceAbandoned) {
  CallMonitor m;
  m.add_name("arm");
  {
    CallScope off(m, 0, "command");
    EXPECT_EQ(m.current().piece, -1);  // not enabled: nothing is stamped
  }
  m.enable();
  {
    CallScope on(m, 0, "command");
    EXPECT_EQ(m.current().piece, 0);
    EXPECT_STREQ(m.current().what, "command");
    EXPECT_EQ(m.piece_name(0), "arm");
  }
  EXPECT_EQ(m.current().piece, -1);
  m.abandon();
  EXPECT_THROW(CallScope(m, 0, "measure"), Abandoned);
}

TEST(SafetyParams, OutOfRangeValuesAreRefusedByName) {
  SafetyParams p;
  p.call_timeout_s = 0.0;
  try {
    validate(p);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("safety.call_timeout_s"), std::string::npos) << e.what();
  }
  p = SafetyParams{};
  p.max_late_periods = 0;
  EXPECT_THROW(validate(p), core::InputError);
}

}  // namespace
}  // namespace vrl::safety
