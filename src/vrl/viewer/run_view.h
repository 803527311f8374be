#pragma once
// The view and recording options of a command that runs learning, and what they build
// around one run. Commands with several runs side by side use LiveView's panels directly.

#include <memory>
#include <string>

#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/viewer/live_view.h"
#include "vrl/viewer/recorder.h"

namespace vrl::viewer {

/// The --view* and --record* options.
struct ViewFlags {
  bool view = false;               ///< --view: serve the live page
  std::string host = "127.0.0.1";  ///< --view-host
  int port = 0;                    ///< --view-port (0: a free port)
  double speed = 1.0;              ///< --view-speed: times real time while viewed (0: unpaced)
  bool record = false;             ///< --record: write replay.csv for `vrl view`
  int record_every = 10;           ///< --record-every
};

/// Throws core::InputError for flags no run can follow: a negative --view-speed.
void check_view_flags(const ViewFlags& flags);

/// Wires the flags into one run: with --view a LiveView (its URL printed on stdout as
/// "view: URL" on its own line) and a pacer, with --record a Recorder, each chained after the
/// observers already in `options`. With neither flag it builds nothing and leaves `options`
/// alone. Keep it alive until run_learning returns. `title` heads the page (empty: "vrl learn
/// --env ENV --seed N (DIR)"). Throws core::InputError for bad flags (check_view_flags) and
/// when the view's address cannot be bound.
class RunView {
 public:
  RunView(const ViewFlags& flags, const experiment::Config& c, const std::string& out_dir,
          double control_dt_s, experiment::RunOptions& options, const std::string& title = "");
  ~RunView();
  RunView(const RunView&) = delete;
  RunView& operator=(const RunView&) = delete;

  /// The live view, or null without --view.
  LiveView* live() { return live_.get(); }

 private:
  struct Chain;
  std::unique_ptr<LiveView> live_;
  std::unique_ptr<Recorder> recorder_;
  std::unique_ptr<Chain> chain_;
};

}  // namespace vrl::viewer
