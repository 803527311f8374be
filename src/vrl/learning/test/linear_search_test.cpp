#include "vrl/learning/linear_search.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "vrl/core/check.h"
#include "vrl/core/rng.h"
#include "vrl/learning/learner.h"
#include "vrl/learning/model_file.h"

namespace vrl::learning {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

const State kMu = LearnerParams{}.mu;

// one trial of `n` decisions at state s; the moves it made
std::vector<double> trial(LinearSearch& l, core::Rng& rng, int n, bool time_limit, const State& s = {0.01, 0, 0, 0}) {
  std::vector<double> u;
  l.begin_trial();
  for (int i = 0; i < n; ++i) u.push_back(l.decide(s, rng));
  if (time_limit) {
    l.end_time_limit();
  } else {
    l.end_failure(s);
  }
  return u;
}

TEST(LinearSearch, TheActionIsTheClippedFeedbackOfTheNormalisedState) {
  LinearPolicy p;
  p.gains = {0.5, -0.25, 1.0, 2.0};
  const State s{0.01, 0.2, -0.004, 0.01};
  // z = 0.5 * 50 * 0.01 - 0.25 * 10 * 0.2 + 1 * 50 * (-0.004) + 2 * 20 * 0.01 = 0.25 - 0.5 - 0.2 + 0.4
  EXPECT_NEAR(linear_action(p, kMu, 0.02, 0.002, s), 0.02 * -0.05 + 0.002, 1e-15);
  // beyond |z| = 1 the move is u_max's
  p.gains = {100, 0, 0, 0};
  EXPECT_DOUBLE_EQ(linear_action(p, kMu, 0.02, 0.0, s), 0.02);
  EXPECT_DOUBLE_EQ(linear_action(p, kMu, 0.02, 0.0, {-0.01, 0, 0, 0}), -0.02);
}

TEST(LinearSearch, KeepsGainsThatHoldAsLongAndSettlesOnASuccess) {
  const LinearParams params;
  LinearSearch l(params, kMu, 0.02, 0.0, {});
  core::Rng rng(7);
  EXPECT_DOUBLE_EQ(l.sigma(), params.sigma0);
  // the first trial's gains are kept whatever it held
  trial(l, rng, 10, false);
  const auto first = l.model().gains;
  EXPECT_EQ(l.model().best_steps, 10);
  EXPECT_NE(first, State{});
  EXPECT_DOUBLE_EQ(l.sigma(), params.sigma0 * params.grow);
  // a shorter trial drops its gains and shrinks sigma
  trial(l, rng, 5, false);
  EXPECT_EQ(l.model().gains, first);
  EXPECT_DOUBLE_EQ(l.sigma(), params.sigma0 * params.grow * params.shrink);
  // a trial to the time limit keeps its gains and settles: the next trial runs them unperturbed
  trial(l, rng, 3, true);
  EXPECT_TRUE(l.model().settled);
  const auto kept = l.model();
  const auto moves = trial(l, rng, 4, true);
  EXPECT_EQ(l.model().gains, kept.gains);
  for (const double u : moves) EXPECT_DOUBLE_EQ(u, linear_action(kept, kMu, 0.02, 0.0, {0.01, 0, 0, 0}));
  // a failure of the settled gains starts the search again from them
  trial(l, rng, 8, false);
  EXPECT_FALSE(l.model().settled);
  EXPECT_EQ(l.model().best_steps, 8);
  EXPECT_EQ(l.model().gains, kept.gains);
}

TEST(LinearSearch, SigmaStaysWithinItsBounds) {
  LinearParams params;
  params.sigma0 = 0.1;
  params.sigma_min = 0.05;
  params.sigma_max = 0.2;
  params.forget = 1.0;  // the best stays the bar
  LinearSearch l(params, kMu, 0.02, 0.0, {});
  core::Rng rng(1);
  for (int i = 0; i < 20; ++i) trial(l, rng, 100 + i, false);  // every trial longer: kept
  EXPECT_DOUBLE_EQ(l.sigma(), 0.2);
  for (int i = 0; i < 40; ++i) trial(l, rng, 1, false);  // every trial shorter: dropped
  EXPECT_DOUBLE_EQ(l.sigma(), 0.05);
}

TEST(LinearSearch, ALuckyTrialIsForgottenTrialByTrial) {
  LinearParams params;
  params.forget = 0.5;
  LinearSearch l(params, kMu, 0.02, 0.0, {});
  core::Rng rng(5);
  trial(l, rng, 100, false);
  trial(l, rng, 10, false);
  EXPECT_EQ(l.model().best_steps, 50);
  trial(l, rng, 10, false);
  EXPECT_EQ(l.model().best_steps, 25);
  const auto before = l.model().gains;
  trial(l, rng, 20, false);
  trial(l, rng, 20, false);  // 20 >= floor(25 / 2): kept
  EXPECT_NE(l.model().gains, before);
  EXPECT_EQ(l.model().best_steps, 20);
}

TEST(LinearSearch, TheSameSeedGivesTheSameSearch) {
  const auto run = [](std::uint64_t seed) {
    LinearSearch l({}, kMu, 0.02, 0.0, {});
    core::Rng rng(seed);
    for (int i = 0; i < 10; ++i) trial(l, rng, 1 + (i * 7) % 5, false);
    return l.model().gains;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(LinearSearch, BadParametersAreNamed) {
  LinearParams p;
  p.sigma0 = 5.0;
  EXPECT_THAT([&] { validate(p); }, ::testing::ThrowsMessage<core::InputError>(HasSubstr("linear.sigma0")));
  p = {};
  p.shrink = 0.0;
  EXPECT_THAT([&] { validate(p); }, ::testing::ThrowsMessage<core::InputError>(HasSubstr("linear.shrink must be in (0, 1]")));
}

TEST(Learner, NamesAndKindsRoundTrip) {
  ASSERT_EQ(learners().size(), 3u);
  for (const auto& l : learners()) {
    LearnerKind k{};
    from_string(l.name, k);
    EXPECT_EQ(k, l.kind);
    EXPECT_EQ(to_string(k), l.name);
  }
  LearnerKind k{};
  EXPECT_THAT([&] { from_string("sac", k); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("run.learner must be one of \"actor_critic\", \"linear\", \"lqr\" (got \"sac\")")));
}

TEST(Learner, AnotherLearnersModelIsRefusedNamingBoth) {
  LearnerSettings s;
  s.kind = LearnerKind::kLinear;
  LearnedModel ac;  // an actor-critic's
  EXPECT_THAT([&] { make_learner(s, ac); },
              ::testing::ThrowsMessage<core::InputError>(
                  HasSubstr("the initial model is a 'actor_critic' learner's, but this run's learner is 'linear'")));
}

TEST(Learner, AVoidTrialTeachesTheLinearLearnerNothing) {
  LearnerSettings s;
  s.kind = LearnerKind::kLinear;
  auto l = make_learner(s, std::nullopt);
  core::Rng rng(2);
  l->begin_trial();
  l->decide({0.01, 0, 0, 0}, 0.0, rng);
  l->end_void();
  EXPECT_EQ(l->snapshot().linear.best_steps, -1);
  EXPECT_EQ(l->snapshot().linear.gains, State{});
  EXPECT_EQ(l->units(), 0);
}

TEST(Learner, CarriedOverGainsRunAsTheyAreFirst) {
  LearnedModel m;
  m.kind = LearnerKind::kLinear;
  m.linear.gains = {1, 0.5, 0.2, 0.3};
  m.linear.best_steps = 6000;
  m.linear.settled = true;
  m.linear.sigma = 0.3;
  LearnerSettings s;
  s.kind = LearnerKind::kLinear;
  auto l = make_learner(s, m);
  core::Rng rng(2);
  l->begin_trial();
  const auto d = l->decide({0.01, 0, 0, 0}, 0.0, rng);
  EXPECT_DOUBLE_EQ(d.u_m, linear_action(m.linear, kMu, s.actor_critic.u_max_m, 0.0, {0.01, 0, 0, 0}));
  EXPECT_EQ(d.sigma, 0.0);
  // its record on the other task does not count here: any first trial is kept
  l->end_failure(0.0, {});
  EXPECT_EQ(l->snapshot().linear.best_steps, 1);
}

std::string temp_path(const char* name) {
  const auto dir = fs::temp_directory_path() / fs::path("vrl-linear-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

TEST(LinearModelFile, RoundTripsBitForBitAndNamesItsLearner) {
  LearnedModel m;
  m.kind = LearnerKind::kLinear;
  m.linear.gains = {0.1 + 1e-17, -2.0 / 3.0, std::nextafter(1.0, 2.0), -0.0};
  m.linear.sigma = 0.123456789;
  m.linear.best_steps = 4242;
  m.linear.settled = true;
  const auto path = temp_path("linear.vrlm");
  save_model(m, {{"seed", 5}}, path);
  const auto loaded = load_model(path);
  EXPECT_EQ(loaded.kind, LearnerKind::kLinear);
  EXPECT_EQ(loaded.header.at("learner"), "linear");
  EXPECT_EQ(loaded.header.at("version"), kLearnerModelFormatVersion);
  for (int j = 0; j < kStateDim; ++j) EXPECT_EQ(std::signbit(loaded.linear.gains[j]), std::signbit(m.linear.gains[j]));
  EXPECT_EQ(loaded.linear.gains, m.linear.gains);
  EXPECT_EQ(loaded.linear.sigma, m.linear.sigma);
  EXPECT_EQ(loaded.linear.best_steps, 4242);
  EXPECT_TRUE(loaded.linear.settled);
  EXPECT_EQ(loaded.learned().units(), 0);
  // an actor-critic model still writes version 1
  LearnedModel ac;
  ac.actor_critic.basis = GaussianBasis(kMu);
  save_model(ac, {}, path);
  EXPECT_EQ(load_model(path).header.at("version"), kModelFormatVersion);
  EXPECT_EQ(load_model(path).kind, LearnerKind::kActorCritic);
}

TEST(LinearModelFile, DamagedFilesAreNamed) {
  LearnedModel m;
  m.kind = LearnerKind::kLinear;
  m.linear.gains = {1, 2, 3, 4};
  const auto path = temp_path("bad.vrlm");
  save_model(m, {}, path);
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  EXPECT_THAT([&] { parse_model(bytes.substr(0, bytes.size() - 10), "t"); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("model file 't': truncated: the linear learner's data need")));
  auto flipped = bytes;
  flipped[bytes.size() - 12] ^= 1;
  EXPECT_THAT([&] { parse_model(flipped, "t"); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("checksum mismatch")));
  auto other = bytes;
  const auto at = other.find("\"linear\"");
  ASSERT_NE(at, std::string::npos);
  other.replace(at, 8, "\"lineax\"");
  EXPECT_THAT([&] { parse_model(other, "t"); },
              ::testing::ThrowsMessage<core::InputError>(HasSubstr("learner 'lineax' is not one this vrl knows")));
}

}  // namespace
}  // namespace vrl::learning

namespace vrl::learning {
namespace {

// a decoupled system in the normalised state z = mu s and move v = u / u_max: z0' = a z0 + b v,
// the other components decay on their own (z' = z / 2), beyond the move's reach; its LQR gain
// (Q = I, R = r) in closed form from the scalar Riccati equation
// b^2 p^2 + (r - r a^2 - b^2) p - r = 0, and no gain on the others
TEST(ModelLqr, FitsTheDynamicsAndGivesTheirLqrGain) {
  const double a = 1.2, b = 0.3, u_max = 0.02;
  LqrParams params;
  params.ridge = 0.0;
  params.r = 0.5;
  ModelLqr l(params, kMu, u_max, 0.0, {});
  core::Rng rng(11), world(12);
  const auto next = [&](const State& s, double u) {
    State z{};
    z[0] = a * (kMu[0] * s[0]) + b * (u / u_max);
    for (int j = 1; j < kStateDim; ++j) z[j] = 0.5 * (kMu[j] * s[j]);
    State out{};
    for (int j = 0; j < kStateDim; ++j) out[j] = z[j] / kMu[j];
    return out;
  };
  for (int t = 0; t < 3; ++t) {
    l.begin_trial();
    State s{};
    for (auto& x : s) x = 0.01 * world.normal();
    for (int n = 0; n < 15; ++n) {
      const double u = l.decide(s, rng);
      s = next(s, u);
    }
    l.end_failure(next(s, l.decide(s, rng)));
  }
  l.begin_trial();
  ASSERT_TRUE(l.model().fitted);
  EXPECT_EQ(l.model().transitions, 3 * 15);  // 16 decisions a trial; the cut-short last is left out
  const double r = params.r;
  const double q = r - r * a * a - b * b;
  const double p = (-q + std::sqrt(q * q + 4 * b * b * r)) / (2 * b * b);
  const double k = a * b * p / (r + b * b * p);
  EXPECT_NEAR(l.model().gains[0], k, 1e-8);
  for (int j = 1; j < kStateDim; ++j) EXPECT_NEAR(l.model().gains[j], 0.0, 1e-8);
  // the action is that feedback, without exploration once settled
  l.end_time_limit();
  EXPECT_TRUE(l.model().settled);
  l.begin_trial();
  const State s{0.001, 0, 0, 0};
  EXPECT_DOUBLE_EQ(l.decide(s, rng), lqr_action(l.model(), kMu, u_max, 0.0, s));
  EXPECT_NEAR(lqr_action(l.model(), kMu, u_max, 0.0, s), u_max * -k * kMu[0] * 0.001, 1e-10);
  EXPECT_EQ(l.exploration(), 0.0);
}

TEST(ModelLqr, AVoidTrialLeavesTheFitAsItWas) {
  ModelLqr l({}, kMu, 0.02, 0.0, {});
  core::Rng rng(1);
  l.begin_trial();
  for (int n = 0; n < 10; ++n) l.decide({0.001 * n, 0, 0, 0}, rng);
  l.end_void();
  EXPECT_EQ(l.model().transitions, 0);
  EXPECT_EQ(l.model().gram, LqrModel{}.gram);
}

TEST(ModelLqr, ItsModelFileRoundTripsBitForBit) {
  LearnedModel m;
  m.kind = LearnerKind::kLqr;
  for (std::size_t i = 0; i < m.lqr.gram.size(); ++i) m.lqr.gram[i] = 1.0 / static_cast<double>(i + 3);
  for (std::size_t i = 0; i < m.lqr.cross.size(); ++i) m.lqr.cross[i] = -std::sqrt(static_cast<double>(i));
  m.lqr.gains = {0.5, -1.5, 2.0 / 3.0, 1e-9};
  m.lqr.transitions = 987;
  m.lqr.fitted = true;
  const auto path = temp_path("lqr.vrlm");
  save_model(m, {}, path);
  const auto loaded = load_model(path);
  EXPECT_EQ(loaded.kind, LearnerKind::kLqr);
  EXPECT_EQ(loaded.lqr.gram, m.lqr.gram);
  EXPECT_EQ(loaded.lqr.cross, m.lqr.cross);
  EXPECT_EQ(loaded.lqr.gains, m.lqr.gains);
  EXPECT_EQ(loaded.lqr.transitions, 987);
  EXPECT_TRUE(loaded.lqr.fitted);
  EXPECT_FALSE(loaded.lqr.settled);
}

}  // namespace
}  // namespace vrl::learning
