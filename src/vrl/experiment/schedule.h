#pragma once
// How long a study's stages take: the order its chains run in (the longest first) and its ETA.

#include <cstddef>
#include <optional>
#include <vector>

#include "vrl/experiment/config.h"

namespace vrl::experiment {

/// What a stage's length depends on most: its environment, and the stage whose model it starts
/// from (none for a chain's first stage, which learns from scratch).
struct StageKind {
  EnvKind stage = EnvKind::kSim;
  std::optional<EnvKind> after;
  bool operator==(const StageKind&) const = default;
};

/// Each stage of a chain with the stage it starts from.
std::vector<StageKind> stage_kinds(const std::vector<EnvKind>& stages);

/// The mean wall time of a stage of this kind in the main job (the default world, two chains at
/// once on two cores), in s: the study's prior before any stage of its own has finished. Only
/// the ratios matter for the order; the ETA rescales them by the stages it has seen.
double prior_stage_s(const StageKind& kind);

/// The order to start chains in, given each chain's stages: the longest by prior_stage_s first,
/// chains of equal length in their given order. The study's wall time is bound by its longest
/// chain, so it must not be the last one started.
std::vector<std::size_t> longest_first(const std::vector<std::vector<EnvKind>>& chains);

/// A study's expected time to finish, from its plan and the stages it has seen: a stage's
/// expected length is the mean of the finished stages of its kind (here, or in the run a resumed
/// stage was reused from) drawn towards its prior (with the weight of two stages); the priors
/// are scaled by the median of the finished stages' times over their kind's typical time once
/// five have finished; a running stage past its expected length is taken to run half as long
/// again; the chains left are laid onto the workers as the runner does, each taking the first
/// free one. Not thread-safe: the caller serialises.
class StudyClock {
 public:
  /// `chains`: each chain's stages, in the order the runner starts the chains; `workers`: how
  /// many chains run at once (>= 1).
  StudyClock(std::vector<std::vector<EnvKind>> chains, int workers);

  /// Stage `stage` of chain `chain` started at `t_s` (any clock, the same for every call).
  void started(std::size_t chain, std::size_t stage, double t_s);
  /// Stage `stage` of chain `chain` ended; it ran `wall_s`. A reused stage (`reused`, from an
  /// earlier run of the study) took `wall_s` in that run and no time here.
  void finished(std::size_t chain, std::size_t stage, double wall_s, bool reused);

  /// The index in chain `chain` of its first stage of environment `stage` that has not ended
  /// (the chain's length when none is left): where a stage the runner names belongs.
  std::size_t stage_of(std::size_t chain, EnvKind stage) const;

  /// Expected seconds from `now_s` until the last chain ends; 0 when every stage has ended.
  double eta_s(double now_s) const;
  /// The expected length of a stage of `kind`, in s.
  double expected_s(const StageKind& kind) const;
  /// The factor the priors are scaled by (1 until kStagesToScale stages have finished).
  double scale() const;
  static constexpr std::size_t kStagesToScale = 5;

 private:
  double expected_s(const StageKind& kind, double scale) const;
  // the finished stages of one kind
  struct KindTotal {
    StageKind kind;
    double wall_s;
    int stages;
  };
  std::vector<std::vector<StageKind>> chains_;
  int workers_;
  std::vector<std::size_t> next_;   // per chain: the first stage that has not ended
  std::vector<double> started_at_;  // per chain: when its running stage began, NaN if none runs
  std::vector<KindTotal> kinds_;    // a handful: one per environment and what it starts from
  std::vector<double> ratios_;      // finished stages' times over their kind's median
};

}  // namespace vrl::experiment
