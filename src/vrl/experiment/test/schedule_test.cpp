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

// with nothing seen, the ETA lays the priors onto the workers
TEST(Schedule, TheEtaLaysTheChainsOntoTheWorkers) {
  const double r = prior_stage_s({K::kReal, std::nullopt});
  const double s = prior_stage_s({K::kSim, std::nullopt});
  const double rs = prior_stage_s({K::kReal, K::kSim});
  StudyClock one({{K::kReal}, {K::kSim, K::kReal}}, 1);
  EXPECT_DOUBLE_EQ(one.eta_s(0), r + s + rs);
  StudyClock two({{K::kReal}, {K::kSim, K::kReal}}, 2);
  EXPECT_DOUBLE_EQ(two.eta_s(0), std::max(r, s + rs));
  // both chains under way; the sim stage ended after 3 s: its kind's mean moves a third of the
  // way to it (a prior weighs two stages), and the real stage after it is still to come
  two.started(0, 0, 0.0);
  two.started(1, 0, 0.0);
  two.finished(1, 0, 3.0, false);
  EXPECT_DOUBLE_EQ(two.expected_s({K::kSim, std::nullopt}), (3.0 + 2 * s) / 3);
  EXPECT_DOUBLE_EQ(two.eta_s(3.0), std::max(r - 3.0, rs));
  two.started(1, 1, 3.0);
  two.finished(1, 1, rs, false);
  two.finished(0, 0, r, false);
  EXPECT_EQ(two.eta_s(r), 0.0);
}

// a running stage past its expected length is a long one: half as long again, never "now"
TEST(Schedule, AStagePastItsExpectedLengthRunsHalfAsLongAgain) {
  const double r = prior_stage_s({K::kReal, std::nullopt});
  StudyClock c({{K::kReal}}, 1);
  c.started(0, 0, 10.0);
  EXPECT_DOUBLE_EQ(c.eta_s(10.0 + 0.25 * r), 0.75 * r);
  EXPECT_DOUBLE_EQ(c.eta_s(10.0 + 3 * r), 1.5 * r);
}

// the machine or the config is slower than the main job's: after five finished stages the
// priors scale by their median ratio, for the kinds not seen too
TEST(Schedule, FiveFinishedStagesScaleThePriors) {
  const double r = prior_stage_s({K::kReal, std::nullopt});
  const double v = prior_stage_s({K::kVirtual, std::nullopt});
  StudyClock c({{K::kReal}, {K::kReal}, {K::kReal}, {K::kReal}, {K::kReal}, {K::kVirtual}}, 1);
  // typical real stages take 60.1 s in the main job (their median); these take twice that
  for (std::size_t i = 0; i < 4; ++i) c.finished(i, 0, 2 * 60.1, false);
  EXPECT_EQ(c.scale(), 1.0);  // four say nothing yet
  c.finished(4, 0, 2 * 60.1, false);
  EXPECT_DOUBLE_EQ(c.scale(), 2.0);
  EXPECT_DOUBLE_EQ(c.expected_s({K::kVirtual, std::nullopt}), 2 * v);
  EXPECT_DOUBLE_EQ(c.expected_s({K::kReal, std::nullopt}), (5 * 2 * 60.1 + 2 * 2 * r) / 7);
  EXPECT_DOUBLE_EQ(c.eta_s(0), 2 * v);
}

// a reused stage (--resume) costs nothing now but tells how long its kind takes
TEST(Schedule, AReusedStageIsHistory) {
  const double r = prior_stage_s({K::kReal, std::nullopt});
  StudyClock c({{K::kReal}, {K::kReal}}, 1);
  c.finished(0, 0, 42.0, true);
  EXPECT_DOUBLE_EQ(c.expected_s({K::kReal, std::nullopt}), (42.0 + 2 * r) / 3);
  EXPECT_DOUBLE_EQ(c.eta_s(0), (42.0 + 2 * r) / 3);
}

}  // namespace
}  // namespace vrl::experiment
