// vrl up: starts a whole local set of nodes as child processes of this binary, shows each
// node's state on one updating line, and tears everything down on Ctrl-C. With --out it also
// starts the learner and runs a learning run across the processes; with --view as well, the
// learner serves the live view and vrl up passes its "view: URL" line on to stdout.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/statvfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "net_view.h"
#include "progress.h"
#include "stop.h"
#include "view_flags.h"
#include "vrl/core/check.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/experiment/config.h"
#include "vrl/net/nodes.h"
#include "vrl/net/transport.h"
#include "vrl/physics/arm_world.h"
#include "vrl/viewer/run_view.h"

namespace vrl::cli {
namespace {
namespace fs = std::filesystem;

struct UpArgs {
  std::string env = "virtual";
  std::int64_t seed = -1;
  std::string config;
  std::vector<std::string> sets;
  std::string out;
  std::string init;
  int max_trials = 0;
  bool curve = false;
  int restarts = 1;
  std::vector<std::string> external;
  bool quiet = false;
  bool force = false;
  bool record_io = false;
  viewer::ViewFlags view;
};

struct Child {
  std::string role;
  std::vector<std::string> args;
  pid_t pid = -1;
  int fd = -1;
  std::string buf;
  std::string endpoint;
  std::string state = "starting";
  int port = 0;
  int restarts = 0;
  bool alive = false;
  int status = 0;
  std::string view_line;  // the learner's "view: URL", passed on to vrl up's stdout
  std::string stop_line;  // the learner's "stopping learner TRIAL SECONDS_LEFT", not yet said
};

std::string self_exe() {
  char path[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof path - 1);
  if (n <= 0) throw core::InputError("vrl up: cannot find its own executable");
  path[n] = '\0';
  return path;
}

std::string describe(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with code {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return fmt::format("killed by signal {} ({})", WTERMSIG(status), strsignal(WTERMSIG(status)));
  return "ended";
}

void spawn(Child& c, const std::string& exe, const std::string& log_path) {
  int p[2];
  VRL_CHECK(pipe(p) == 0);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  VRL_CHECK(pid >= 0);
  if (pid == 0) {
    // a node must not outlive its supervisor (vrl up killed by SIGKILL would leave it holding
    // its port): the kernel sends SIGTERM, which a node obeys by its safe state and exit. The
    // parent may have died before prctl, which getppid tells.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(1);
    // and its status lines to a dead supervisor's pipe must not kill it before its safe state
    signal(SIGPIPE, SIG_IGN);
    // child: its own process group, so the terminal's Ctrl-C reaches only vrl up, which forwards it
    setpgid(0, 0);
    dup2(p[1], STDOUT_FILENO);
    const int log = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (log >= 0) dup2(log, STDERR_FILENO);
    close(p[0]);
    close(p[1]);
    std::vector<char*> argv;
    std::string exe_copy = exe;
    argv.push_back(exe_copy.data());
    for (auto& a : c.args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  close(p[1]);
  fcntl(p[0], F_SETFL, O_NONBLOCK);
  c.pid = pid;
  c.fd = p[0];
  c.alive = true;
  c.buf.clear();
  c.state = "starting";
}

// reads what a child printed; returns false at end of file
void drain(Child& c) {
  char tmp[4096];
  for (;;) {
    const ssize_t n = read(c.fd, tmp, sizeof tmp);
    if (n <= 0) break;
    c.buf.append(tmp, static_cast<std::size_t>(n));
  }
  std::size_t nl;
  while ((nl = c.buf.find('\n')) != std::string::npos) {
    const std::string line = c.buf.substr(0, nl);
    c.buf.erase(0, nl + 1);
    const std::string ready = "vrl-node: ready " + c.role + " ";
    const std::string state = "vrl-node: state " + c.role + " ";
    if (line.rfind(ready, 0) == 0) {
      c.endpoint = line.substr(ready.size());
      c.port = std::stoi(c.endpoint.substr(c.endpoint.rfind(':') + 1));
      c.state = "ready";
    } else if (line.rfind(state, 0) == 0) {
      c.state = line.substr(state.size());
    } else if (line.rfind("vrl-node: stopping " + c.role + " ", 0) == 0) {
      c.stop_line = line.substr(std::string("vrl-node: stopping ").size() + c.role.size() + 1);
    } else if (line.rfind("view: ", 0) == 0) {
      c.view_line = line;
    } else if (!line.empty()) {
      c.state = line;  // the learner's final line
    }
  }
}

class Display {
 public:
  explicit Display(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void show(const std::vector<Child*>& kids) {
    std::string line = "[vrl up]";
    for (const auto* c : kids)
      line += fmt::format(" {}: {} |", c->role, c->alive ? c->state : "down");
    line.pop_back();
    if (quiet_ || line == last_) return;
    last_ = line;
    if (tty_) {
      // one terminal line (issue 22 item 17): the learner's progress first, the nodes' states
      // cut before it on a narrow terminal
      std::vector<std::string> parts;
      for (const auto* c : kids) {
        auto part = fmt::format("{}: {}", c->role, c->alive ? c->state : "down");
        if (c->role == "learner") {
          parts.insert(parts.begin(), "[vrl up] " + part);
        } else {
          parts.push_back(std::move(part));
        }
      }
      if (parts[0].rfind("[vrl up]", 0) != 0) parts[0] = "[vrl up] " + parts[0];
      std::fprintf(stderr, "\r\033[K%s", fit_line(parts, terminal_columns(STDERR_FILENO)).c_str());
      open_ = true;
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
  }
  void note(const std::string& text) {
    if (open_) std::fprintf(stderr, "\n");
    open_ = false;
    last_.clear();
    std::fprintf(stderr, "%s\n", text.c_str());
  }
  // a line on stdout, where scripts read it (the view's URL), even with --quiet
  void print(const std::string& text) {
    if (open_) std::fprintf(stderr, "\n");
    open_ = false;
    last_.clear();
    std::printf("%s\n", text.c_str());
    std::fflush(stdout);
  }
  ~Display() {
    if (open_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_, tty_, open_ = false;
  std::string last_;
};

void terminate(Child& c, int sig) {
  if (c.alive) kill(c.pid, sig);
}

// waits up to `s` seconds for the child to end
bool reap(Child& c, double s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(s);
  while (c.alive) {
    const pid_t r = waitpid(c.pid, &c.status, WNOHANG);
    if (r == c.pid) {
      c.alive = false;
      drain(c);
      close(c.fd);
      return true;
    }
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

int run_up(const UpArgs& a) {
  std::vector<std::string> overrides = a.sets;
  overrides.push_back("run.env=\"" + a.env + "\"");
  if (a.seed >= 0) overrides.push_back("run.seed=" + std::to_string(a.seed));
  if (a.max_trials > 0) overrides.push_back("run.max_trials=" + std::to_string(a.max_trials));
  const auto config = experiment::load_config(a.config, overrides);
  net::validate(config.net);
  if (config.run.env == experiment::EnvKind::kSim) {
    throw core::InputError("vrl up: only --env virtual and --env real run across processes (got '" +
                           std::string(experiment::to_string(config.run.env)) + "')");
  }
  // the view shows the learner's run; the nodes alone have no trials to show
  if (a.view.view && a.out.empty()) {
    throw core::InputError(
        "vrl up: --view needs --out: without it only the nodes run, and there is no learning to "
        "show");
  }
  // checked here too, so that a bad speed is reported before any node starts
  networked_view_flags(a.view, config);
  // the nodes of the stage: virtual space is driven by the device, the real pole is tracked
  const std::vector<std::string> roles =
      config.run.env == experiment::EnvKind::kVirtual ? std::vector<std::string>{"robot", "device", "virtual"}
                                  : std::vector<std::string>{"robot", "tracker"};
  // the nodes started elsewhere, checked before anything is made
  std::map<std::string, std::string> external;
  for (const auto& e : a.external) {
    const auto eq = e.find('=');
    if (eq == std::string::npos)
      throw core::InputError("--external '" + e + "': expected ROLE=ENDPOINT");
    const auto role = e.substr(0, eq);
    if (std::find(roles.begin(), roles.end(), role) == roles.end()) {
      throw core::InputError("--external '" + e + "': the role must be one of the " +
                             std::string(experiment::to_string(config.run.env)) + " stage's nodes (" +
                             fmt::format("{}", fmt::join(roles, ", ")) + ")");
    }
    // checked here, named: a bad one would otherwise end in the socket library's "Invalid argument"
    if (const auto why = endpoint_problem(e.substr(eq + 1)); !why.empty()) {
      throw core::InputError("--external " + role + ": " + why);
    }
    external[role] = e.substr(eq + 1);
  }
  // the robot node loads the arm's model only when the learner's session starts, and would then
  // refuse the run after the nodes and the folder were made: a model MuJoCo cannot load (or a
  // pole setting it does not fit) is reported now, as vrl learn reports it
  if (external.count("robot") == 0) {
    const physics::ArmWorld probe(
        envs::arm_params(config.hardware, config.timing, config.run.env == experiment::EnvKind::kReal));
  }
  const std::string exe = self_exe();
  // where the nodes' logs (and keys) go
  const fs::path dir = a.out.empty()
                           ? fs::temp_directory_path() / fmt::format("vrl-up-{}", getpid())
                           : fs::path(a.out);
  // one run per folder, as vrl learn; the learner is told the folder is claimed (the nodes' logs go
  // there)
  core::FolderLock out_lock;  // held while the nodes run
  if (!a.out.empty()) out_lock = experiment::claim_run_dir(a.out, a.force);
  {
    std::error_code ec;
    fs::create_directories(dir / "logs", ec);
    if (ec)
      throw core::InputError(
          fmt::format("vrl up: cannot create '{}': {}", (dir / "logs").string(), ec.message()));
  }
  std::vector<std::string> common;
  if (!a.config.empty()) common = {"--config", a.config};
  for (const auto& s : overrides) {
    common.push_back("--set");
    common.push_back(s);
  }
  std::vector<std::string> server_keys, client_keys;
  if (a.curve) {
    const auto kd = (dir / "keys").string();
    // this set's own throwaway keys, made anew each time
    net::write_keypair(net::generate_keypair(), kd, "node", true);
    net::write_keypair(net::generate_keypair(), kd, "learner", true);
    server_keys = {"--key", kd + "/node.key", "--allow", kd + "/learner.pub"};
    client_keys = {"--key", kd + "/learner.key", "--server-key", kd + "/node.pub"};
  }

  Display display(a.quiet);
  std::vector<std::unique_ptr<Child>> nodes;
  for (const std::string& role : roles) {
    auto c = std::make_unique<Child>();
    c->role = role;
    if (external.count(role) != 0) {
      c->endpoint = external[role];
      c->state = "external";
      nodes.push_back(std::move(c));
      continue;
    }
    c->args = {"node", role, "--port", "0"};
    c->args.insert(c->args.end(), common.begin(), common.end());
    c->args.insert(c->args.end(), server_keys.begin(), server_keys.end());
    spawn(*c, exe, (dir / "logs" / (role + ".log")).string());
    nodes.push_back(std::move(c));
  }
  std::vector<Child*> all;
  for (auto& c : nodes) all.push_back(c.get());

  // every node announces its endpoint before the learner starts
  const auto t_ready = std::chrono::steady_clock::now();
  const auto teardown = [&](const std::string& why) {
    if (!why.empty()) display.note(why);
    for (auto* c : all) terminate(*c, SIGTERM);
    for (auto* c : all) {
      if (!reap(*c, 3.0)) {
        terminate(*c, SIGKILL);
        reap(*c, 1.0);
      }
    }
  };
  for (;;) {
    bool ready = true;
    for (auto* c : all) {
      if (!c->alive) {
        if (c->state == "external") continue;
        teardown("");
        throw core::InputError(fmt::format("vrl up: the {} node did not start: {} (see {})",
                                           c->role, describe(c->status),
                                           (dir / "logs" / (c->role + ".log")).string()));
      }
      drain(*c);
      reap(*c, 0.0);
      ready = ready && !c->endpoint.empty();
    }
    if (ready) break;
    if (std::chrono::steady_clock::now() - t_ready > std::chrono::seconds(20)) {
      teardown("");
      throw core::InputError("vrl up: the nodes did not announce themselves within 20 s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  std::unique_ptr<Child> learner;
  if (!a.out.empty()) {
    learner = std::make_unique<Child>();
    learner->role = "learner";
    learner->args = {"node", "learner", "--out", a.out, "--out-claimed"};
    if (!a.init.empty()) learner->args.insert(learner->args.end(), {"--init", a.init});
    if (a.record_io) learner->args.push_back("--record-io");
    for (const auto& n : nodes) {
      learner->args.push_back("--" + n->role);
      learner->args.push_back(n->endpoint);
    }
    learner->args.insert(learner->args.end(), common.begin(), common.end());
    learner->args.insert(learner->args.end(), client_keys.begin(), client_keys.end());
    if (a.view.view) {
      learner->args.insert(learner->args.end(), {"--view", "--view-host", a.view.host,
                                                 "--view-port", std::to_string(a.view.port),
                                                 "--view-speed", fmt::format("{}", a.view.speed)});
    }
    spawn(*learner, exe, (dir / "logs" / "learner.log").string());
    all.push_back(learner.get());
  }

  int rc = 0;
  bool stopping = false;
  bool stop_now_sent = false;
  std::string failure;
  for (;;) {
    std::vector<pollfd> fds;
    for (auto* c : all) {
      if (c->alive) fds.push_back({c->fd, POLLIN, 0});
    }
    poll(fds.data(), fds.size(), 100);
    for (auto* c : all) {
      if (!c->alive) continue;
      drain(*c);
      reap(*c, 0.0);
      if (c->alive || c == learner.get()) continue;
      // a node died
      if (stopping) continue;
      const std::string what =
          fmt::format("the {} node (pid {}) {}", c->role, c->pid, describe(c->status));
      if (c->restarts < a.restarts) {
        ++c->restarts;
        display.note("vrl up: " + what + fmt::format("; restarting it on port {}", c->port));
        c->args = {"node", c->role, "--port", std::to_string(c->port)};
        c->args.insert(c->args.end(), common.begin(), common.end());
        c->args.insert(c->args.end(), server_keys.begin(), server_keys.end());
        spawn(*c, exe, (dir / "logs" / (c->role + ".log")).string());
      } else {
        display.note("vrl up: " + what);
        failure = what;
        if (learner == nullptr) stopping = true;
        // with a learner, it notices, stops the others and ends with its own message
      }
    }
    if (learner != nullptr && !learner->view_line.empty()) {
      display.print(learner->view_line);
      learner->view_line.clear();
    }
    if (learner != nullptr && !learner->stop_line.empty()) {
      // "TRIAL SECONDS" from the learner: how long the trial it finishes first may still take
      int trial = 0;
      double left_s = -1.0;
      if (std::sscanf(learner->stop_line.c_str(), "%d %lf", &trial, &left_s) == 2 && trial > 0) {
        display.note(fmt::format("vrl up: the learner finishes trial {} first{}; {}", trial,
                                 left_s >= 0 ? fmt::format(" (at most {:.0f} s left)", std::ceil(left_s)) : "",
                                 stop_again_hint(g_stop_signal.load())));
      }
      learner->stop_line.clear();
    }
    display.show(all);
    if (learner != nullptr && !learner->alive) {
      rc = WIFEXITED(learner->status) ? WEXITSTATUS(learner->status) : 1;
      if (stopping && rc == 0) rc = 130;
      if (!WIFEXITED(learner->status)) failure = "the learner " + describe(learner->status);
      break;
    }
    if (g_stop.load() && !stopping) {
      stopping = true;
      if (learner == nullptr) {
        display.note(g_stop_signal.load() == SIGINT ? "vrl up: stopping (Ctrl-C)" : "vrl up: stopping (SIGTERM)");
        break;
      }
      // the learner ends its trial, stops the arm and writes its files; the nodes stay up for it
      display.note("vrl up: stopping after the learner's current trial; " + stop_again_hint(g_stop_signal.load()));
      terminate(*learner, SIGINT);
      rc = 130;
    }
    if (stopping && learner != nullptr && g_stop_now.load() && !stop_now_sent) {
      // the second Ctrl-C: the learner voids the trial in progress and ends at once
      stop_now_sent = true;
      display.note("vrl up: stopping now");
      terminate(*learner, SIGINT);
    }
    if (stopping && learner == nullptr) break;
  }
  if (learner != nullptr && learner->alive) {
    terminate(*learner, SIGINT);
    reap(*learner, 10.0);
  }
  if (learner != nullptr && !learner->state.empty()) display.note(learner->state);
  teardown("");
  if (learner != nullptr && rc != 0 && rc != 130) {
    // the learner's own words on why the run ended
    std::ifstream log(dir / "logs" / "learner.log");
    bool said = false;
    for (std::string line; std::getline(log, line);) {
      if (line.rfind("vrl: error:", 0) == 0) {
        std::fprintf(stderr, "%s\n", line.c_str());
        said = true;
      }
    }
    if (!said) {
      // its log could not say (a full disk takes the log too)
      struct statvfs fsinfo {};
      const bool full = statvfs(dir.c_str(), &fsinfo) == 0 && fsinfo.f_bavail == 0;
      std::fprintf(
          stderr, "vrl: error: the learner ended with exit code %d and %s holds no reason%s\n", rc,
          (dir / "logs" / "learner.log").c_str(),
          full ? fmt::format(": the file system holding {} is full", dir.string()).c_str() : "");
    }
  }
  if (!failure.empty()) {
    if (rc == 0) rc = 1;
    std::fprintf(stderr, "vrl: error: %s; logs in %s\n", failure.c_str(), (dir / "logs").c_str());
  }
  return rc;
}

}  // namespace

void add_up_command(CLI::App& app, std::vector<Command>& out) {
  auto a = std::make_shared<UpArgs>();
  auto* cmd = app.add_subcommand(
      "up", "start a local set of nodes (and, with --out, a learning run across them)");
  cmd->add_option("--env", a->env,
                  "environment: virtual (robot, device, virtual) or real (robot, tracker)");
  add_seed_option(cmd, a->seed, "random seed (default: the config's run.seed)");
  cmd->add_option("--config", a->config, "TOML config file")->check(input_file("config file"));
  cmd->add_option("--set", a->sets, "override one setting, key=value (repeatable)");
  cmd->add_option("--out", a->out,
                  "run a learning run into this folder (the same files as vrl learn)");
  add_max_trials_option(cmd, a->max_trials, "trial cap");
  cmd->add_option("--init", a->init,
                  "continue from this model file (transfer, as vrl learn --init)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--curve", a->curve, "encrypt and authenticate every link with fresh CURVE keys");
  cmd->add_option("--restarts", a->restarts,
                  "restart a node that dies this many times (default 1)")
      ->check(integer_in(0, 100));
  cmd->add_option("--external", a->external,
                  "ROLE=ENDPOINT: use a node started elsewhere (a bridge)");
  cmd->add_flag("--quiet", a->quiet, "no status line");
  cmd->add_flag("--record-io", a->record_io,
                "the learner writes io.vrlrec: every measurement it gets and every command it gives, "
                "with times, for vrl replay");
  cmd->add_flag("--force", a->force,
                "replace the run in a non-empty --out (removes the files a run writes there first, "
                "and refuses, "
                "removing nothing, if the folder holds any other file)");
  add_view_flags(
      cmd, a->view, "",
      "with --out, serve a live view of the learner's run (prints 'view: URL'); the nodes "
      "alone (no --out) have nothing to show",
      "with --view, times real time (default 1; 0: unpaced); net.clock = \"realtime\" is never "
      "paced, it runs at real time already");
  out.push_back({cmd, [a] { return run_up(*a); }});
}

}  // namespace vrl::cli
