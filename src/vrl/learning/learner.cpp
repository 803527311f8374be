#include "vrl/learning/learner.h"

#include <fmt/format.h>

#include <array>

#include "vrl/core/check.h"
#include "vrl/core/config.h"

namespace vrl::learning {
namespace {

constexpr std::array<LearnerInfo, 3> kLearners = {{
    {LearnerKind::kActorCritic, "actor_critic",
     "the paper's actor-critic on an adaptive normalized Gaussian basis (eqs. 2-11; [learner])"},
    {LearnerKind::kLinear, "linear",
     "random search over linear feedback gains, kept when a trial holds as long as the best ([linear])"},
    {LearnerKind::kLqr, "lqr",
     "least-squares fit of the decision-to-decision dynamics and its LQR feedback, refitted every trial ([lqr])"},
}};

class ActorCriticLearner final : public Learner {
 public:
  ActorCriticLearner(const LearnerParams& p, Model m) : ac_(p, std::move(m)) {}
  LearnerKind kind() const override { return LearnerKind::kActorCritic; }
  void begin_trial() override { ac_.begin_trial(); }
  Decision decide(const State& s, double reward, core::Rng& rng) override { return ac_.decide(s, reward, rng); }
  void end_failure(double reward, const State& failing_state) override { ac_.end_failure(reward, failing_state); }
  void end_time_limit() override { ac_.end_time_limit(); }
  // as a time limit: not a terminal state, nothing is learned
  void end_void() override { ac_.end_time_limit(); }
  LearnedModel snapshot() const override {
    LearnedModel m;
    m.actor_critic = ac_.model();
    return m;
  }
  int units() const override { return ac_.model().size(); }
  bool unit_cap_reached() const override { return ac_.unit_cap_reached(); }

 private:
  ActorCritic ac_;
};

// a learner of feedback gains, the linear search's or the model-based one's, as Learner
template <class Core, LearnerKind Kind, auto Field>
class FeedbackLearner final : public Learner {
 public:
  template <class Params, class Model>
  FeedbackLearner(const Params& p, const LearnerSettings& s, Model m)
      : core_(p, s.actor_critic.mu, s.actor_critic.u_max_m, s.actor_critic.u_bias_m, m) {}
  LearnerKind kind() const override { return Kind; }
  void begin_trial() override { core_.begin_trial(); }
  Decision decide(const State& s, double /*reward*/, core::Rng& rng) override {
    Decision d;
    d.u_m = core_.decide(s, rng);
    d.sigma = core_.exploration();
    return d;
  }
  void end_failure(double /*reward*/, const State& failing_state) override { core_.end_failure(failing_state); }
  void end_time_limit() override { core_.end_time_limit(); }
  void end_void() override { core_.end_void(); }
  LearnedModel snapshot() const override {
    LearnedModel m;
    m.kind = Kind;
    m.*Field = core_.model();
    return m;
  }
  int units() const override { return 0; }

 private:
  Core core_;
};

using LinearLearner = FeedbackLearner<LinearSearch, LearnerKind::kLinear, &LearnedModel::linear>;
using LqrLearner = FeedbackLearner<ModelLqr, LearnerKind::kLqr, &LearnedModel::lqr>;

// another run's gains on a new task: settled ones tried as they are first; their record was
// on the other task
LinearPolicy carried_over(LinearPolicy p) {
  p.best_steps = -1;
  return p;
}

}  // namespace

std::string_view to_string(LearnerKind k) { return kLearners[static_cast<std::size_t>(k)].name; }

void from_string(std::string_view text, LearnerKind& out) {
  for (const auto& l : kLearners) {
    if (l.name == text) {
      out = l.kind;
      return;
    }
  }
  std::string list;
  for (const auto& l : kLearners) list += (list.empty() ? "\"" : ", \"") + std::string(l.name) + "\"";
  throw core::InputError(fmt::format("config: run.learner must be one of {} (got \"{}\")", list, text));
}

std::span<const LearnerInfo> learners() { return kLearners; }

std::unique_ptr<Learner> make_learner(const LearnerSettings& settings, std::optional<LearnedModel> initial) {
  if (initial && initial->kind != settings.kind) {
    throw core::InputError(fmt::format("the initial model is a '{}' learner's, but this run's learner is '{}' "
                                       "(run.learner); continue with the learner that wrote it",
                                       to_string(initial->kind), to_string(settings.kind)));
  }
  switch (settings.kind) {
    case LearnerKind::kActorCritic:
      return std::make_unique<ActorCriticLearner>(settings.actor_critic, initial ? std::move(initial->actor_critic) : Model{});
    case LearnerKind::kLinear:
      // a model carried over runs as it is first: the search starts again from its gains
      return std::make_unique<LinearLearner>(settings.linear, settings,
                                             initial ? carried_over(initial->linear) : LinearPolicy{});
    case LearnerKind::kLqr:
      // the other task's transitions stay in the fit; its settled gains run as they are first
      return std::make_unique<LqrLearner>(settings.lqr, settings, initial ? initial->lqr : LqrModel{});
  }
  VRL_CHECK(false && "every learner is built above");
  return nullptr;
}

}  // namespace vrl::learning
