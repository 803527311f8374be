#include "vrl/experiment/schedule.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace vrl::experiment {
namespace {

using K = EnvKind;

const std::vector<std::vector<EnvKind>> kTable1 = {
    {K::kReal}, {K::kSim, K::kReal}, {K::kVirtual, K::kReal}};

TEST(Schedule, StagesKnowWhatTheyStartFrom) {
  const auto k = stage_kinds({K::kVirtual, K::kReal});
  ASSERT_EQ(k.size(), 2u);
  EXPECT_EQ(k[0], (StageKind{K::kVirtual, std::nullopt}));
  EXPECT_EQ(k[1], (StageKind{K::kReal, K::kVirtual}));
}

// virtual space and then the real task is Table 1's longest chain (the one-stage real_only was
// started last when chains were ordered by their number of stages); the two-stage simulation
// chain, whose first stage takes under a second, is the shortest
TEST(Schedule, TheLongestChainStartsFirst) {
  const auto order = longest_first(kTable1);
  EXPECT_EQ(order, (std::vector<std::size_t>{2, 0, 1}));
  // equal chains keep their order
  const auto same = longest_first({{K::kSim}, {K::kSim}, {K::kReal}, {K::kSim}});
  EXPECT_EQ(same, (std::vector<std::size_t>{2, 0, 1, 3}));
}

// with nothing seen, the ETA lays the priors onto the workers; each finished stage replaces
// its kind's prior, and the others are rescaled by how the finished ones compared
TEST(Schedule, TheEtaLaysTheChainsOntoTheWorkers) {
  const double r = prior_stage_s({K::kReal, std::nullopt});
  const double s = prior_stage_s({K::kSim, std::nullopt});
  const double rs = prior_stage_s({K::kReal, K::kSim});
  // one worker: everything in a row
  StudyClock one({{K::kReal}, {K::kSim, K::kReal}}, 1);
  EXPECT_DOUBLE_EQ(one.eta_s(0), r + s + rs);
  // two workers: the two chains side by side
  StudyClock two({{K::kReal}, {K::kSim, K::kReal}}, 2);
  EXPECT_DOUBLE_EQ(two.eta_s(0), std::max(r, s + rs));
  // the sim stage took twice its prior: its kind is now known, the others scaled by 2
  two.started(1, 0, 0.0);
  two.started(0, 0, 0.0);
  two.finished(1, 0, 2 * s, false);
  EXPECT_DOUBLE_EQ(two.expected_s({K::kSim, std::nullopt}), 2 * s);
  EXPECT_DOUBLE_EQ(two.expected_s({K::kReal, K::kSim}), 2 * rs);
  EXPECT_DOUBLE_EQ(two.eta_s(2 * s), std::max(2 * r - 2 * s, 2 * rs));
  // a stage past its expected length is expected to end soon, never in the past
  EXPECT_DOUBLE_EQ(two.eta_s(100 * r), std::max(0.1 * 2 * r, 2 * rs));
  two.started(1, 1, 2 * s);
  two.finished(1, 1, 2 * rs, false);
  two.finished(0, 0, 2 * r, false);
  EXPECT_EQ(two.eta_s(3 * r), 0.0);
}

// a reused stage (--resume) costs nothing now but tells how long its kind takes
TEST(Schedule, AReusedStageIsHistory) {
  StudyClock c({{K::kReal}, {K::kReal}}, 1);
  c.finished(0, 0, 42.0, true);
  EXPECT_DOUBLE_EQ(c.expected_s({K::kReal, std::nullopt}), 42.0);
  EXPECT_DOUBLE_EQ(c.eta_s(0), 42.0);
}

// a kind's length is the mean of its stages once several have finished; a kind not seen yet
// takes its prior, scaled as the seen ones compared with theirs
TEST(Schedule, AKindsLengthIsTheMeanOfItsStagesDrawnToItsScaledPrior) {
  const double s = prior_stage_s({K::kSim, std::nullopt});
  const double r = prior_stage_s({K::kReal, std::nullopt});
  StudyClock c({{K::kSim}, {K::kSim}, {K::kSim}, {K::kReal}}, 1);
  c.finished(0, 0, 1.0, false);
  c.finished(1, 0, 100.0, false);
  c.finished(2, 0, 2.0, false);
  EXPECT_DOUBLE_EQ(c.expected_s({K::kSim, std::nullopt}), 103.0 / 3);
  EXPECT_DOUBLE_EQ(c.expected_s({K::kReal, std::nullopt}), r * 103.0 / (3 * s));
  // one short stage of a kind moves its estimate a third of the way from the scaled prior
  StudyClock d({{K::kReal}, {K::kSim}, {K::kSim}}, 1);
  d.finished(1, 0, 2 * s, false);
  d.finished(0, 0, r, false);
  const double scale = (2 * s + r) / (s + r);
  EXPECT_DOUBLE_EQ(d.expected_s({K::kSim, std::nullopt}), (2 * s + 2 * s * scale) / 3);
}

}  // namespace
}  // namespace vrl::experiment
