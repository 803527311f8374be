// vrl node ROLE: one part of the networked set (docs/protocol.md) as its own process.
//   robot, device, virtual, tracker: serve requests until SIGINT/SIGTERM;
//   learner: runs the learning over them (virtual: robot, device, virtual; real: robot,
//   tracker), writing the same run files as vrl learn; --view serves its live view.
// A node announces itself on stdout with "vrl-node: ready ROLE ENDPOINT" and every change of
// state with "vrl-node: state ROLE STATE", which is what vrl up reads.

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "net_view.h"
#include "view_flags.h"
#include "vrl/core/check.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/net/node_thread.h"
#include "vrl/net/remote_env.h"
#include "vrl/viewer/run_view.h"

namespace vrl::cli {
namespace {

struct NodeArgs {
  std::string role;
  std::string config;
  std::vector<std::string> sets;
  std::string host;
  int port = -1;
  std::string key, allow, server_key;
  std::string log;
  // learner
  std::string robot, device, virt, tracker;
  std::string env;
  std::int64_t seed = -1;
  int max_trials = 0;
  std::string out;
  std::string init;
  bool force = false;
  bool record_io = false;
  bool out_claimed =
      false;  // vrl up claimed --out for this learner, and writes the nodes' logs there
  viewer::ViewFlags view;
};

void announce(const std::string& what) {
  std::printf("vrl-node: %s\n", what.c_str());
  std::fflush(stdout);
}

experiment::Config node_config(const NodeArgs& a) {
  std::vector<std::string> o = a.sets;
  if (!a.env.empty()) o.push_back("run.env=\"" + a.env + "\"");
  if (a.seed >= 0) o.push_back("run.seed=" + std::to_string(a.seed));
  if (a.max_trials > 0) o.push_back("run.max_trials=" + std::to_string(a.max_trials));
  if (!a.host.empty()) o.push_back("net.bind_host=\"" + a.host + "\"");
  auto c = experiment::load_config(a.config, o);
  net::validate(c.net);
  return c;
}

int run_server(const NodeArgs& a, net::pb::Role role) {
  const auto c = node_config(a);
  zmq::context_t ctx(1);
  net::EventLog log(a.role);
  if (!a.log.empty()) log.open(a.log);
  auto node = net::make_node(role, c.net, log, c.hardware.arm.model_path);
  const int offset = net::port_offset(role);
  const int port = a.port >= 0 ? a.port : (c.net.base_port == 0 ? 0 : c.net.base_port + offset);
  // refused client keys go to the event log (and so to --log), throttled
  net::Server server(ctx, c.net.bind_host, port,
                     net::ServerSecurity{a.key, a.allow, log.security_log()},
                     static_cast<std::size_t>(c.net.max_message_bytes));
  log.log(fmt::format("listening on {}{}", server.endpoint(), server.curve() ? " (CURVE)" : ""));
  announce(fmt::format("ready {} {}", a.role, server.endpoint()));
  net::ServeOptions o;
  o.quit = &g_stop;
  o.on_state = [&](std::string_view s) { announce(fmt::format("state {} {}", a.role, s)); };
  const auto st = net::serve(server, *node, log, o);
  // the process ends: the safe state first
  node->stop("the node is shutting down");
  log.log(
      fmt::format("exit: {} requests, {} refused, {} frames rejected ({} malformed, {} oversized, {} of "
                  "another version, {} badly framed), {} clients refused",
                  st.requests, st.refused, st.rejects.total(), st.rejects.malformed,
                  st.rejects.oversized, st.rejects.version, st.rejects.framing, server.refused_clients()));
  return 0;
}

// the learner's progress as state lines
class LearnerStatus final : public experiment::RunObserver {
 public:
  explicit LearnerStatus(int max_trials) : max_(max_trials) {}
  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary& s) override {
    announce(fmt::format("state learner trial {}/{} best {:.1f}s{}", r.trial, max_, s.best_hold_s,
                         r.fault ? " (void)" : ""));
  }
  // how long the trial that must end first may still take, for vrl up to say (issue 22 item 17)
  void on_stop_pending(int trial, double wall_s_left) override {
    announce(fmt::format("stopping learner {} {}", trial, std::isfinite(wall_s_left) ? wall_s_left : -1.0));
  }

 private:
  int max_;
};

int run_learner(const NodeArgs& a) {
  auto c = node_config(a);
  if (c.run.env == experiment::EnvKind::kSim) {
    throw core::InputError(
        "vrl node learner: only the virtual and real environments run across processes (run.env is "
        "\"" +
        std::string(experiment::to_string(c.run.env)) + "\"); pass --env virtual or --env real");
  }
  if (a.out.empty()) throw core::InputError("vrl node learner: --out is required");
  const auto view_flags = networked_view_flags(a.view, c);
  // one run per folder, as vrl learn
  core::FolderLock out_lock;  // held for the run (vrl up holds it for its learner)
  if (!a.out_claimed) out_lock = experiment::claim_run_dir(a.out, a.force);
  net::EventLog log("learner");
  log.open((std::filesystem::path(a.out) / "events.log").string());
  // by default the nodes listen on this host at base + their offset
  const auto at = [&](const std::string& ep, net::pb::Role role) {
    return !ep.empty()
               ? ep
               : fmt::format("tcp://127.0.0.1:{}", c.net.base_port + net::port_offset(role));
  };
  net::RemoteOptions ro;
  ro.endpoints = {at(a.robot, net::pb::ROBOT), at(a.device, net::pb::DEVICE),
                  at(a.virt, net::pb::VIRTUAL), at(a.tracker, net::pb::TRACKER)};
  ro.security = {a.key, a.server_key};
  // the first Ctrl-C ends the run after its trial (run_learning); the second stops the links at
  // once
  ro.stop = &g_stop_now;
  ro.log = &log;
  announce("state learner connecting");
  experiment::RunSummary s;
  nlohmann::json links = nlohmann::json::array();
  nlohmann::json timing = nullptr;
  std::string gave_up;
  {
    LearnerStatus status(c.run.max_trials);
    experiment::RunOptions opt;
    opt.out_dir = a.out;
    opt.init_model = a.init;
    opt.observer = &status;
    opt.stop = &g_stop;
    opt.stop_now = &g_stop_now;
    opt.command_line = g_command_line;
    opt.record_io = a.record_io;
    // the live view (prints "view: URL", which vrl up passes on), built only with --view and
    // before connecting, so that an address in use is reported before any node is touched
    viewer::RunView view(view_flags, c, a.out, c.timing.control_dt_s, opt,
                         fmt::format("vrl node learner --env {} --seed {}, {} clock  ({})",
                                     experiment::to_string(c.run.env), c.run.seed,
                                     experiment::to_string(c.net.clock), a.out));
    net::RemoteEnv env(c, ro);
    s = experiment::run_learning(c, env, opt);
    if (env.gave_up()) gave_up = env.fault();
    for (const auto& l : env.link_stats()) {
      links.push_back({{"role", l.role},
                       {"requests", l.requests},
                       {"timeouts", l.timeouts},
                       {"rejected_replies", l.rejected_replies},
                       {"sessions", l.sessions},
                       {"rejected_frames", l.rejected_frames},
                       {"rejected_readings", l.rejected_readings}});
    }
    if (c.net.clock == experiment::Clock::kRealtime) {
      // every control period's timing, as CSV
      experiment::write_file_atomically(std::filesystem::path(a.out) / "timing.csv",
                                        env.timing().csv());
      std::vector<double> late, cycle, lat;
      for (const auto& r : env.timing().records()) {
        late.push_back(r.wake_late_s);
        cycle.push_back(r.cycle_s);
        lat.push_back(r.latency_s);
      }
      const auto js = [](const net::Spread& sp) {
        return nlohmann::json{
            {"median_us", sp.median * 1e6}, {"p99_us", sp.p99 * 1e6}, {"max_us", sp.max * 1e6}};
      };
      timing = {{"periods", env.timing().periods()},
                {"overruns", env.timing().overruns()},
                {"jitter", js(net::spread(late))},
                {"cycle", js(net::spread(cycle))},
                {"sensor_to_command", js(net::spread(lat))}};
    }
  }
  const nlohmann::json net_summary = {
      {"clock", experiment::to_string(c.net.clock)},
      {"links", links},
      {"timing", timing},
      {"events", log.count()},
      {"ended_by_lost_node", gave_up.empty() ? nlohmann::json(nullptr) : nlohmann::json(gave_up)}};
  experiment::write_file_atomically(std::filesystem::path(a.out) / "net.json",
                                    net_summary.dump(2) + "\n");
  if (const auto e = log.write_error(); !e.empty())
    throw core::InputError(e + " (the run's other files are complete)");
  // a run that a lost node or an abort ended is not "done"
  announce(fmt::format("state learner {} {}", gave_up.empty() && s.aborted.empty() ? "done" : "aborted", s.trials));
  if (!gave_up.empty()) {
    std::fprintf(stderr,
                 "vrl: error: %s; the run ended after trial %d (the files in %s are complete)\n",
                 gave_up.c_str(), s.trials, a.out.c_str());
    return 3;
  }
  if (!s.aborted.empty()) {
    std::fprintf(
        stderr,
        "vrl: error: the run was aborted after trial %d: %s (the files in %s are complete)\n",
        s.trials, s.aborted.c_str(), a.out.c_str());
    return 3;
  }
  std::printf("%s after %d trials (first success: %s), %d units, %.1f s; results in %s\n",
              s.reached ? "stop rule met" : (s.interrupted ? "interrupted" : "trial cap reached"),
              s.trials, s.first_success ? std::to_string(s.first_success).c_str() : "none",
              s.units_critic, s.wall_s, a.out.c_str());
  return s.interrupted ? 130 : 0;
}

int run_node(const NodeArgs& a) {
  if (a.role == "learner") return run_learner(a);
  const auto role = net::role_from_name(a.role);
  if (role != net::pb::ROBOT && role != net::pb::DEVICE && role != net::pb::VIRTUAL &&
      role != net::pb::TRACKER) {
    throw core::InputError("vrl node: unknown role '" + a.role +
                           "' (robot, device, virtual, tracker or learner)");
  }
  return run_server(a, role);
}

}  // namespace

void add_node_command(CLI::App& app, std::vector<Command>& out) {
  auto a = std::make_shared<NodeArgs>();
  auto* cmd = app.add_subcommand(
      "node", "run one networked node: robot, device, virtual, tracker or learner");
  cmd->add_option("role", a->role, "robot | device | virtual | tracker | learner")->required();
  cmd->add_option("--config", a->config, "TOML config file (default: built-in paper settings)")
      ->check(input_file("config file"));
  cmd->add_option("--set", a->sets, "override one setting, key=value (repeatable)");
  cmd->add_option("--host", a->host, "address to listen on (default net.bind_host)");
  add_port_option(cmd, a->port, "port to listen on (default net.base_port + offset; 0 = ephemeral)");
  cmd->add_option("--key", a->key,
                  "this node's CURVE key pair (vrl keygen); required off loopback");
  cmd->add_option("--allow", a->allow,
                  "server: allowed client public keys (files, comma-separated)");
  cmd->add_option("--server-key", a->server_key, "learner: the nodes' CURVE public key");
  cmd->add_option("--log", a->log, "append events to this file too");
  cmd->add_option("--robot", a->robot,
                  "learner: the robot node's endpoint, e.g. tcp://127.0.0.1:47810")
      ->check(endpoint());
  cmd->add_option("--device", a->device, "learner: the device node's endpoint")->check(endpoint());
  cmd->add_option("--virtual", a->virt, "learner: the virtual-space node's endpoint")->check(endpoint());
  cmd->add_option("--tracker", a->tracker, "learner: the tracker node's endpoint (--env real)")->check(endpoint());
  cmd->add_option("--env", a->env, "learner: environment (virtual or real)");
  add_seed_option(cmd, a->seed, "learner: random seed");
  add_max_trials_option(cmd, a->max_trials, "learner: trial cap");
  cmd->add_option("--out", a->out, "learner: output folder");
  cmd->add_option("--init", a->init, "learner: continue from this model file");
  cmd->add_flag("--force", a->force,
                "learner: replace the run in a non-empty --out (removes the files a run writes "
                "there first, and "
                "refuses, removing nothing, if the folder holds any other file)");
  // vrl up has claimed --out already and writes the nodes' logs into it
  cmd->add_flag("--record-io", a->record_io, "learner: write io.vrlrec for vrl replay");
  cmd->add_flag("--out-claimed", a->out_claimed)->group("");
  add_view_flags(
      cmd, a->view, "learner: ", "serve a live view of the run (prints 'view: URL')",
      "with --view, times real time (default 1; 0: unpaced); net.clock = \"realtime\" is never "
      "paced, it runs at real time already");
  out.push_back({cmd, [a] { return run_node(*a); }});
}

}  // namespace vrl::cli
