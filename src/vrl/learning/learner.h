#pragma once
// The learner a run uses, behind one interface: the paper's actor-critic (actor_critic.h) is
// the first; a random search over linear feedback gains (linear_search.h) the second.

#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include "vrl/core/rng.h"
#include "vrl/learning/actor_critic.h"
#include "vrl/learning/linear_search.h"
#include "vrl/learning/model_lqr.h"

namespace vrl::learning {

/// Which learner a run uses (run.learner).
enum class LearnerKind {
  kActorCritic,  ///< "actor_critic": the paper's, eqs. (2)-(11)
  kLinear,       ///< "linear": random search over linear feedback gains
  kLqr,          ///< "lqr": a least-squares fit of the dynamics, and its LQR feedback
};

/// The names run.learner takes ("actor_critic", "linear", "lqr").
std::string_view to_string(LearnerKind k);
/// Parses those names; throws core::InputError naming run.learner and its values otherwise.
void from_string(std::string_view text, LearnerKind& out);

/// A learner's name and what it is, one a line in `vrl learn --list-learners`.
struct LearnerInfo {
  LearnerKind kind;
  std::string_view name;
  std::string_view summary;
};
std::span<const LearnerInfo> learners();

/// What a learner has learned: what its model file holds.
struct LearnedModel {
  LearnerKind kind = LearnerKind::kActorCritic;
  Model actor_critic;   ///< kActorCritic: the basis and both networks
  LinearPolicy linear;  ///< kLinear: the gains and the search's state
  LqrModel lqr;         ///< kLqr: the fit's statistics and its gains
  /// Units of the basis for trials.csv's units columns (0 for a learner without one).
  int units() const { return kind == LearnerKind::kActorCritic ? actor_critic.size() : 0; }
};

/// The parameters of every learner; a run uses the one its kind names.
struct LearnerSettings {
  LearnerKind kind = LearnerKind::kActorCritic;
  LearnerParams actor_critic;
  LinearParams linear;
  LqrParams lqr;
};

/// One learner's mutable state over a run. decide() is called once per decision with the
/// reward earned on arrival; every trial ends with end_failure(), end_time_limit() or
/// end_void().
class Learner {
 public:
  virtual ~Learner() = default;
  virtual LearnerKind kind() const = 0;
  virtual void begin_trial() = 0;
  virtual Decision decide(const State& s, double reward, core::Rng& rng) = 0;
  virtual void end_failure(double reward, const State& failing_state) = 0;
  virtual void end_time_limit() = 0;
  /// The trial is void (a sensor fault, a refused observation): nothing is learned from it.
  virtual void end_void() = 0;
  /// A copy of what it has learned so far (a void trial's run keeps the copy from its start).
  virtual LearnedModel snapshot() const = 0;
  /// Units of its basis now (0 without one).
  virtual int units() const = 0;
  /// Whether an actor-critic reached learner.max_units.
  virtual bool unit_cap_reached() const { return false; }
};

/// The learner `settings.kind` names, continuing from `initial` (none: afresh). Throws
/// core::InputError when `initial` is another learner's model, or when the learner refuses it
/// (another metric, more units than the cap).
std::unique_ptr<Learner> make_learner(const LearnerSettings& settings, std::optional<LearnedModel> initial);

}  // namespace vrl::learning
