// vrl view: a run folder served as the live view's page, with a scrubber over its trials.

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "vrl/experiment/config.h"
#include "vrl/viewer/replay.h"

namespace vrl::cli {
namespace {

struct ViewArgs {
  std::string dir;
  std::string host = "127.0.0.1";
  int port = 0;
};

int run_view(const ViewArgs& a) {
  auto run = viewer::load_run(a.dir);
  viewer::ViewOptions o;
  o.host = a.host;
  o.port = a.port;
  o.title = "vrl view " + a.dir;
  // the drawing's scale from the run's own config; the defaults when it cannot be read
  if (!run.config_toml.empty()) {
    try {
      o.scene = viewer::scene_of(experiment::load_config(a.dir + "/config.toml", {}));
    } catch (const core::InputError& e) {
      std::fprintf(stderr, "vrl: warning: %s; drawing with the default scene\n", e.what());
    }
  }
  const int trials = static_cast<int>(run.trials.size());
  const int recorded = static_cast<int>(run.motion.size());
  viewer::ReplayView view(std::move(run), o);
  std::printf("view: %s\n", view.url().c_str());
  std::printf("%d trials, motion of %d; Ctrl-C ends\n", trials, recorded);
  std::fflush(stdout);
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  return 0;
}

}  // namespace

void add_view_command(CLI::App& app, std::vector<Command>& out) {
  auto args = std::make_shared<ViewArgs>();
  auto* cmd = app.add_subcommand("view", "look through a run folder in the browser (trials, curves, pendulum motion)");
  cmd->add_option("DIR", args->dir, "run folder (vrl learn --out; --record adds the motion of more trials)")->required();
  cmd->add_option("--view-host", args->host, "address to bind (default 127.0.0.1)");
  cmd->add_option("--view-port", args->port, "port (default 0: a free one)");
  out.push_back({cmd, [args] { return run_view(*args); }});
}

}  // namespace vrl::cli
