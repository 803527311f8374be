// The wall-clock plant against a clock the test drives: its deadlines, its trial time and its
// overruns, with no sleeping.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/rng.h"
#include "vrl/envs/wall_clock_plant.h"

namespace vrl::envs {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

// a clock that only moves when the plant sleeps or the test says so
struct FakeClock {
  double now = 100.0;
  std::vector<double> sleeps;
  WallClockPlant::Clock clock() {
    return {[this] { return now; },
            [this](double t) {
              sleeps.push_back(t);
              now = t;
            }};
  }
};

TEST(WallClockPlant, EachStepReturnsAtItsTrialTimeFromTheFirstStepsOrigin) {
  FakeClock c;
  WallClockPlant plant(0.001, c.clock());
  core::Rng rng(1);
  EXPECT_EQ(plant.trial_time_s(), 0.0);
  plant.begin_trial(0.0);
  // the warm-up's first step, at trial time -0.5 s, is due at once
  plant.physics_step(-0.5, true, rng);
  EXPECT_TRUE(c.sleeps.empty());
  EXPECT_NEAR(plant.trial_time_s(), -0.5, 1e-9);
  plant.physics_step(-0.499, true, rng);
  plant.physics_step(-0.498, true, rng);
  ASSERT_EQ(c.sleeps.size(), 2u);
  EXPECT_DOUBLE_EQ(c.sleeps[0], 100.001);
  EXPECT_DOUBLE_EQ(c.sleeps[1], 100.002);
  EXPECT_NEAR(plant.trial_time_s(), -0.498, 1e-9);
  EXPECT_EQ(plant.overruns(), 0);
}

TEST(WallClockPlant, ALateStepReturnsAtOnceAndCountsAsAnOverrun) {
  FakeClock c;
  WallClockPlant plant(0.001, c.clock());
  core::Rng rng(1);
  plant.begin_trial(0.0);
  plant.physics_step(0.0, false, rng);
  // the loop was held up 5 ms: the step due at 1 ms starts 4 ms late
  c.now += 0.005;
  plant.physics_step(0.001, false, rng);
  EXPECT_TRUE(c.sleeps.empty());
  EXPECT_EQ(plant.overruns(), 1);
  // less than one step late is no overrun (and no wait), and an early step waits
  plant.physics_step(0.0045, false, rng);
  plant.physics_step(0.007, false, rng);
  EXPECT_EQ(plant.overruns(), 1);
  EXPECT_THAT(c.sleeps, ElementsAre(100.007));
}

TEST(WallClockPlant, ANewTrialStartsItsClockAgain) {
  FakeClock c;
  WallClockPlant plant(0.001, c.clock());
  core::Rng rng(1);
  plant.begin_trial(0.0);
  plant.physics_step(0.0, false, rng);
  plant.physics_step(0.001, false, rng);
  // the learner took 2 s between the trials: no overrun, the new trial is due from now
  c.now += 2.0;
  plant.begin_trial(0.1);
  plant.physics_step(-0.5, true, rng);
  EXPECT_EQ(plant.overruns(), 0);
  EXPECT_NEAR(plant.trial_time_s(), -0.5, 1e-9);
}

TEST(WallClockPlant, ASensibleStepIsRequired) {
  for (double dt : {0.0, -0.001, 0.5}) {
    try {
      WallClockPlant plant(dt);
      ADD_FAILURE() << dt;
    } catch (const core::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("timing.physics_dt_s must be in (0, 0.1]")) << dt;
    }
  }
}

TEST(WallClockPlant, TheSteadyClockKeepsTheDeadlines) {
  // the real clock: a step never returns before its deadline (returning late is allowed)
  WallClockPlant plant(0.001);
  core::Rng rng(1);
  plant.begin_trial(0.0);
  plant.physics_step(0.0, false, rng);
  for (int i = 1; i <= 20; ++i) {
    plant.physics_step(0.001 * i, false, rng);
    EXPECT_GE(plant.trial_time_s(), 0.001 * i - 1e-9) << i;
  }
}

}  // namespace
}  // namespace vrl::envs
