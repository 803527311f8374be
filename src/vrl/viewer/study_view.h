#pragma once
// The live view of a study: every stage of every chain (condition and seed) gets its own
// panel, so a chain's virtual or simulation stage is shown beside its real stage while the
// chains run in parallel on the study's worker threads.

#include <memory>
#include <string>
#include <vector>

#include "vrl/experiment/config.h"
#include "vrl/experiment/study.h"
#include "vrl/viewer/live_view.h"
#include "vrl/viewer/run_view.h"

namespace vrl::viewer {

/// The panel of one stage: "condition/seedN/stage". The page groups the panels of one chain
/// (the part before the last '/') side by side.
std::string study_panel(const std::string& condition, int seed, experiment::EnvKind stage);

/// Wires --view into a study. It creates every panel up front (creating one allocates; the
/// order is seeds, then the table's conditions, then stages), prints "view: URL" on stdout on
/// its own line, and chains each stage's panel after the hooks already in `options`: the run
/// observer, the control observer (the pendulum) and the end of a stage, which marks the
/// panel finished with how it ended. flags.speed > 0 holds every running stage to that many
/// times real time; 0 leaves the study unpaced. Without flags.view it builds nothing and
/// leaves `options` alone. Keep it alive until run_table1 returns. Throws core::InputError
/// for a negative speed or an address that cannot be bound.
class StudyView {
 public:
  StudyView(const ViewFlags& flags, const experiment::Config& base, experiment::StudyOptions& options);
  ~StudyView();
  StudyView(const StudyView&) = delete;
  StudyView& operator=(const StudyView&) = delete;

  /// The live view, or null without --view.
  LiveView* live() { return live_.get(); }

 private:
  struct Stage;
  std::unique_ptr<LiveView> live_;
  std::vector<std::unique_ptr<Stage>> stages_;
};

}  // namespace vrl::viewer
