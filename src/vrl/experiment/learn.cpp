#include "vrl/experiment/learn.h"

#include <fmt/format.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string_view>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/files.h"
#include "vrl/core/fnv1a.h"
#include "vrl/core/units.h"
#include "vrl/envs/io_record.h"
#include "vrl/envs/watched_env.h"
#include "vrl/safety/supervisor.h"
#include "vrl/experiment/provenance.h"
#include "vrl/learning/model_file.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

void prepare_out_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw core::InputError(fmt::format("output folder '{}': cannot create it: {}", dir.string(), ec.message()));
  }
  const fs::path probe = dir / ".vrl-write-test";
  std::ofstream f(probe);
  if (!f) throw core::InputError(fmt::format("output folder '{}': not writable", dir.string()));
  f.close();
  fs::remove(probe, ec);
}

// trials.csv, a row at a time as each trial ends: after a full disk it still holds only
// complete rows
using core::RowFile;

// the first seconds of the current trial, in buffers sized once
class TraceRecorder final : public envs::ControlObserver {
 public:
  TraceRecorder(std::size_t capacity, envs::ControlObserver* next) : cap_(capacity), next_(next) {
    buf_.reserve(capacity);
    prev_.reserve(capacity);
  }
  // the previous trial's trace is kept, for a trial that is made void
  void begin_trial() {
    std::swap(buf_, prev_);
    buf_.clear();
  }
  void void_trial() { std::swap(buf_, prev_); }
  void on_control_step(const envs::ControlSample& s) override {
    if (buf_.size() < cap_) buf_.push_back(s);
    if (next_ != nullptr) next_->on_control_step(s);
  }
  std::string csv() const {
    std::string out = "t_s,x_command_m,x_measured_m,theta_deg\n";
    for (const auto& s : buf_) {
      out += fmt::format("{:.2f},{:.6f},{:.6f},{:.5f}\n", s.t_s, s.x_command_m, s.x_measured_m,
                         s.theta_rad * 180.0 / core::kPi);
    }
    return out;
  }

 private:
  std::size_t cap_;
  std::vector<envs::ControlSample> buf_, prev_;
  envs::ControlObserver* next_;
};

constexpr int kMaxFaultsInARow = 10;
// how long theta may repeat itself bit for bit before the observation counts as frozen
constexpr double kFrozenTheta_s = 2.0;

std::string fault_reason(const envs::Env& env) {
  const auto why = env.fault();
  return why.empty() ? std::string("the environment reported a fault") : std::string(why);
}

// The last line before the learner: a value no sensor of this task can report (not finite, or
// past any physical pendulum and hand) is a broken sensor or link, never the learner's input.
// The environments check their own inputs first; this catches what they let through. The hand
// (and the cart it drives) is never twice the workspace out: the arm is stopped at its edge.
std::string implausible(const envs::Observation& o, double x_max_m) {
  struct Limit {
    const char* name;
    double value;
    double max;
    const char* unit;
  };
  const Limit limits[] = {{"theta", o.theta_rad, 1e3, "rad"},
                          {"theta_dot", o.theta_dot_rad_s, 1e3, "rad/s"},
                          {"x", o.x_m, x_max_m, "m"},
                          {"x_dot", o.x_dot_m_s, 1e3, "m/s"}};
  for (const auto& l : limits) {
    if (!std::isfinite(l.value) || std::abs(l.value) > l.max) {
      return fmt::format("an implausible observation, {} = {} {} (plausible: within ±{} {})", l.name, l.value, l.unit,
                         l.max, l.unit);
    }
  }
  return {};
}

learning::State to_state(const envs::Observation& o) {
  return {o.theta_rad, o.theta_dot_rad_s, o.x_m, o.x_dot_m_s};
}

}  // namespace

std::string config_hash(const std::string& toml_text) {
  return fmt::format("fnv1a64:{:016x}", core::fnv1a(toml_text.data(), toml_text.size()));
}

namespace {
// whether `dir` holds anything but the lock file
bool holds_files(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().filename() != core::kFolderLockFile) return true;
  }
  if (ec) throw core::InputError(fmt::format("output folder '{}': cannot list it: {}", dir.string(), ec.message()));
  return false;
}
}  // namespace

core::FolderLock hold_out_dir(const fs::path& dir) {
  std::error_code ec;
  const auto st = fs::symlink_status(dir, ec);
  if (fs::exists(st) && !fs::is_directory(fs::status(dir, ec))) {
    throw core::InputError(fmt::format("output folder '{}': not a folder", dir.string()));
  }
  fs::create_directories(dir, ec);
  if (ec) throw core::InputError(fmt::format("output folder '{}': cannot create it: {}", dir.string(), ec.message()));
  return core::lock_folder(dir);
}

core::FolderLock claim_out_dir(const fs::path& dir, bool force, const std::function<bool(const fs::path&, bool)>& ours,
                               const std::string& hint) {
  // held before the folder is looked at: a second claim is refused, never mixed in
  auto lock = hold_out_dir(dir);
  std::error_code ec;
  if (!holds_files(dir)) return lock;
  if (!force) throw core::InputError(fmt::format("output folder '{}' already holds files: {}", dir.string(), hint));
  // look through everything first: nothing is removed unless all of it is vrl's
  std::vector<fs::path> files, folders, foreign;
  fs::recursive_directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const auto rel = it->path().lexically_relative(dir);
    if (rel == core::kFolderLockFile) continue;  // this claim's own, held
    const bool folder = it->is_directory(ec) && !it->is_symlink(ec);
    if (!ours(rel, folder)) {
      foreign.push_back(rel);
      if (folder) it.disable_recursion_pending();
    } else {
      (folder ? folders : files).push_back(it->path());
    }
  }
  if (ec) throw core::InputError(fmt::format("output folder '{}': cannot list it: {}", dir.string(), ec.message()));
  if (!foreign.empty()) {
    std::string names;
    for (std::size_t i = 0; i < foreign.size() && i < 5; ++i) names += (i ? ", " : "") + foreign[i].string();
    if (foreign.size() > 5) names += fmt::format(" and {} more", foreign.size() - 5);
    throw core::InputError(fmt::format(
        "output folder '{}' holds files vrl does not write there ({}): --force removes only vrl's own "
        "files, so nothing was removed; move them away or choose another folder", dir.string(), names));
  }
  for (const auto& f : files) {
    if (!fs::remove(f, ec) && ec) {
      throw core::InputError(fmt::format("--force: cannot remove '{}': {}", f.string(), ec.message()));
    }
  }
  // deepest first: a folder is listed before what it holds
  for (auto f = folders.rbegin(); f != folders.rend(); ++f) {
    if (!fs::remove(*f, ec) && ec) {
      throw core::InputError(fmt::format("--force: cannot remove '{}': {}", f->string(), ec.message()));
    }
  }
  return lock;
}

bool is_run_file(const fs::path& rel, bool is_folder) {
  const auto parts = std::distance(rel.begin(), rel.end());
  const std::string name = rel.filename().string();
  if (parts == 2 && rel.begin()->string() == "logs") return !is_folder && rel.extension() == ".log";  // vrl up's node logs
  if (parts == 2 && rel.begin()->string() == "keys") {  // vrl up --curve's throwaway keys
    return !is_folder && (name == "node.key" || name == "node.pub" || name == "learner.key" || name == "learner.pub");
  }
  if (parts != 1) return false;
  if (is_folder) return name == "logs" || name == "keys";
  std::string base = name;
  if (base.size() > 4 && base.ends_with(".tmp")) base.resize(base.size() - 4);
  for (const char* f : {"config.toml", "trials.csv", "model.vrlm", "trace.csv", "summary.json", "replay.csv",
                        "replay_trials.csv", "events.log", "net.json", "timing.csv", kIoRecordFile, ".vrl-write-test",
                        core::kFolderLockFile}) {
    if (base == f) return true;
  }
  return false;
}

core::FolderLock claim_run_dir(const std::string& dir, bool force) {
  return claim_out_dir(dir, force, is_run_file,
                "a second run would mix its files with the first's; choose another --out, or pass "
                "--force to replace the run in it");
}

RunSummary RunSummary::from_json(const nlohmann::json& j) {
  RunSummary s;
  s.reached = j.at("reached").get<bool>();
  s.interrupted = j.at("interrupted").get<bool>();
  s.trials = j.at("trials").get<int>();
  s.first_success = j.at("first_success").is_null() ? 0 : j.at("first_success").get<int>();
  s.units_critic = j.at("units_critic").get<int>();
  s.units_actor = j.at("units_actor").get<int>();
  s.unit_cap_reached = j.at("unit_cap_reached").get<bool>();
  s.steps = j.at("steps").get<std::int64_t>();
  s.best_hold_s = j.at("best_hold_s").get<double>();
  s.faults = j.at("faults").get<int>();
  s.late_periods = j.value("late_periods", std::int64_t{0});  // absent before the supervisor
  s.aborted = j.at("aborted").is_null() ? "" : j.at("aborted").get<std::string>();
  s.wall_s = j.at("wall_s").get<double>();
  return s;
}

nlohmann::json RunSummary::to_json(const Config& c, const nlohmann::json& init) const {
  return {
      {"reached", reached},
      {"interrupted", interrupted},
      {"trials", trials},
      {"first_success", first_success == 0 ? nlohmann::json(nullptr) : nlohmann::json(first_success)},
      {"units_critic", units_critic},
      {"units_actor", units_actor},
      {"unit_cap_reached", unit_cap_reached},
      {"steps", steps},
      {"best_hold_s", best_hold_s},
      {"wall_s", wall_s},
      {"seed", c.run.seed},
      {"env", to_string(c.run.env)},
      {"stop_rule", fmt::format("{} consecutive successes of {} steps", c.run.successes_to_stop,
                                c.run.success_steps)},
      {"init_model", init},
      {"config_hash", config_hash(to_toml(c))},
      {"faults", faults},
      {"late_periods", late_periods},
      {"aborted", aborted.empty() ? nlohmann::json(nullptr) : nlohmann::json(aborted)},
      {"format", "vrl-summary/1"},
  };
}

std::unique_ptr<envs::Env> make_env(const Config& c) {
  const auto seed = static_cast<std::uint64_t>(c.run.seed);
  switch (c.run.env) {
    case EnvKind::kSim: return std::make_unique<envs::SimEnv>(c.task, c.timing);
    case EnvKind::kVirtual: return std::make_unique<envs::VirtualEnv>(c.task, c.timing, c.hardware, seed);
    case EnvKind::kReal: return std::make_unique<envs::RealEnv>(c.task, c.timing, c.hardware, seed);
  }
  VRL_CHECK(false && "every environment is built above");
  return nullptr;
}

RunSummary run_learning(const Config& c, envs::Env& world, const RunOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path dir = options.out_dir;
  prepare_out_dir(dir);

  // the initial model and where it came from
  std::optional<learning::LearnedModel> initial;
  nlohmann::json init_record = nullptr;
  std::string init_bytes;  // the file whole, for a record
  if (options.initial != nullptr) {
    initial = options.initial->model;
    init_record = options.initial->record;
  } else if (!options.init_model.empty()) {
    auto loaded = learning::load_model(options.init_model);
    initial = loaded.learned();
    init_record = {{"path", options.init_model},
                   {"units", initial->units()},
                   {"provenance", loaded.header.value("provenance", nlohmann::json::object())}};
    if (initial->kind != learning::LearnerKind::kActorCritic) init_record["learner"] = to_string(initial->kind);
    if (options.record_io) {
      std::ifstream f(options.init_model, std::ios::binary);
      init_bytes.assign(std::istreambuf_iterator<char>(f), {});
      // the bytes a replay will use must be the model just read
      learning::parse_model(init_bytes, options.init_model);
    }
  }
  auto learner_ptr = learning::make_learner({c.run.learner, c.learner, c.linear, c.lqr}, std::move(initial));
  learning::Learner& learner = *learner_ptr;

  // an earlier run's summary goes first: from here on the folder's files are this run's, and
  // until this run's summary is written last, nothing claims they are finished
  {
    std::error_code ec;
    fs::remove(dir / "summary.json", ec);
    if (ec) throw core::InputError(fmt::format("cannot remove the earlier '{}': {}", (dir / "summary.json").string(), ec.message()));
  }
  write_file_atomically(dir / "config.toml", to_toml(c));
  RowFile trials_csv(dir / "trials.csv");
  // a wall-clock run counts its late control periods per trial
  const bool paced = world.paced();
  trials_csv.append(paced ? "trial,steps,hold_s,units_critic,units_actor,success,end,late_periods\n"
                          : "trial,steps,hold_s,units_critic,units_actor,success,end\n");

  // separate streams, so that changing the environment does not change exploration
  core::Rng master(static_cast<std::uint64_t>(c.run.seed));
  core::Rng env_rng = master.split();
  core::Rng learner_rng = master.split();

  // with record_io the learner meets the world through a recorder
  std::optional<envs::RecordingEnv> recorder;
  if (options.record_io) {
    envs::IoRecordHeader h;
    h.env_name = std::string(world.name());
    h.control_dt_s = world.control_dt_s();
    h.control_steps_per_decision = world.control_steps_per_decision();
    const std::string toml = to_toml(c);
    nlohmann::json meta{{"format", "vrl-io/1"},
                        {"config_toml", toml},
                        {"config_hash", config_hash(toml)},
                        {"init_model", init_record},
                        {"provenance", provenance_json(options.command_line)}};
    // what ran the hardware, so that a replay's summary names it too
    if (options.summary_extra.contains("hardware_plugin")) meta["hardware_plugin"] = options.summary_extra["hardware_plugin"];
    h.meta = meta.dump();
    h.attachment = init_bytes;
    recorder.emplace(world, dir / kIoRecordFile, std::move(h));
  }
  envs::Env& env = recorder ? static_cast<envs::Env&>(*recorder) : world;
  // the hardware is stopped at every end, first and once: deactivated at a normal end,
  // e-stopped on any other (a fault, a stop now, an exception on its way out)
  struct HardwareStop {
    envs::Env& env;
    bool normal = false;
    std::string reason = "the run ended by an error";
    bool done = false;
    void now() {
      if (done) return;
      done = true;
      try {
        if (normal) {
          env.shutdown();
        } else {
          env.estop(reason);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "\nvrl: error: stopping the hardware at the run's end: %s\n", e.what());
        if (normal) {
          try {
            env.estop(std::string("its deactivation failed: ") + e.what());
          } catch (const std::exception&) {
          }
        }
      }
    }
    ~HardwareStop() { now(); }
  } hardware_stop{env};

  const double dt = env.control_dt_s();
  TraceRecorder trace(static_cast<std::size_t>(c.run.trace_seconds / dt + 0.5), options.control_observer);
  env.set_observer(&trace);
  // a failed write ends the run by an exception: the environment must not keep the trace
  struct Unobserve {
    envs::Env& env;
    ~Unobserve() { env.set_observer(nullptr); }
  } unobserve{env};

  const auto provenance = [&](const RunSummary& s) {
    return nlohmann::json{{"env", to_string(c.run.env)}, {"seed", c.run.seed}, {"trials", s.trials},
                          {"reached", s.reached}, {"init_model", init_record}};
  };

  // the model as the last whole trial left it, for a trial made void (a stop now, a fault)
  learning::LearnedModel before_trial;
  bool voided = false;
  std::string env_error;  // an exception from the environment, which ends the run
  std::string bad_observation;  // why the trial's observation was refused
  std::int64_t late_before = 0;

  RunSummary sum;
  int streak = 0;
  int faults_in_a_row = 0;
  bool cap_warned = false;
  while (sum.trials < c.run.max_trials && !sum.reached) {
    if (options.stop != nullptr && options.stop->load()) {
      sum.interrupted = true;
      break;
    }
    const int trial = sum.trials + 1;
    trace.begin_trial();
    before_trial = learner.snapshot();
    learner.begin_trial();
    bad_observation.clear();
    // what the environment throws is a fault of the hardware (a lab's driver, a link), not of
    // the learner: the run ends with the trial void and every file whole
    const auto env_threw = [&](const char* call, const std::exception& e) {
      env_error = fmt::format("the {} environment's {}() failed: {}", world.name(), call, e.what());
    };
    envs::Observation obs;
    try {
      obs = env.reset(env_rng);
    } catch (const envs::BadInput&) {
      throw;  // not a fault of the hardware: the run is not a run
    } catch (const std::exception& e) {
      env_threw("reset", e);
    }
    double reward = c.reward.alive;
    int steps = 0;
    bool failed = false;
    bool fault = false;
    bool ended = false;  // the learner was told how the trial ended
    bool stop_seen = false;
    // a void trial says why as it happens
    const auto warn_void = [&](std::string_view why) {
      std::fprintf(stderr, "\nvrl: warning: trial %d is void: %.*s\n", trial, static_cast<int>(why.size()), why.data());
    };
    // an observation the learner must not see voids the trial (issue 22 items 6, 9)
    const auto refuse = [&](std::string why) {
      bad_observation = std::move(why);
      warn_void(bad_observation);
      fault = true;
      return true;
    };
    // (the text is built only on a refusal: this runs every decision)
    const auto refuse_observation = [&](int after_steps) {
      const auto why = implausible(obs, 2 * c.hardware.safety.workspace_x_m);
      if (why.empty()) return false;
      const std::string when =
          after_steps == 0 ? "at the trial's start" : fmt::format("after {} control steps", after_steps);
      return refuse(fmt::format("the {} environment gave {} {}", world.name(), why, when));
    };
    // a pole under gravity never holds its angle to the last bit for seconds: a value that does is
    // a frozen sensor or a link that repeats itself (issue 22 item 9); eq. (1)'s exact state
    // may, once a controller brings it to rest
    double held_theta = obs.theta_rad;
    int held_steps = 0;
    const bool measured = !world.exact_state();
    const auto frozen = [&](int new_steps) {
      if (!measured) return false;
      if (obs.theta_rad != held_theta) {
        held_theta = obs.theta_rad;
        held_steps = 0;
        return false;
      }
      held_steps += new_steps;
      if (held_steps * dt < kFrozenTheta_s) return false;
      return refuse(fmt::format("the {} environment gave theta = {} rad unchanged for {:.2f} s after {} control steps, "
                                "which no pole under gravity shows: a frozen sensor or link",
                                world.name(), held_theta, held_steps * dt, steps));
    };
    if (env_error.empty()) refuse_observation(0);
    const auto trial_start = std::chrono::steady_clock::now();
    while (env_error.empty() && !fault && steps < c.run.success_steps) {
      if (options.stop != nullptr && options.stop->load(std::memory_order_relaxed)) {
        if (options.stop_now != nullptr && options.stop_now->load()) {
          voided = true;
          break;
        }
        if (!stop_seen && options.observer != nullptr) {
          // a paced or converged trial can run for minutes: say how long, at this pace
          const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - trial_start).count();
          const double left = steps > 0 ? elapsed / steps * (c.run.success_steps - steps) : std::nan("");
          options.observer->on_stop_pending(trial, left);
        }
        stop_seen = true;
      }
      const auto d = learner.decide(to_state(obs), reward, learner_rng);
      if (options.observer != nullptr) options.observer->on_decision(trial, obs, d);
      envs::StepResult r;
      try {
        r = env.step(d.u_m, env_rng);
      } catch (const envs::BadInput&) {
        throw;
      } catch (const std::exception& e) {
        env_threw("step", e);
        break;
      }
      steps += r.control_steps;
      obs = r.obs;
      if (refuse_observation(steps) || frozen(r.control_steps)) {
        learner.end_void();
        ended = true;
        break;
      }
      if (r.status == envs::StepStatus::kFailed) {
        learner.end_failure(c.reward.failure, to_state(obs));
        failed = true;
        break;
      }
      if (r.status == envs::StepStatus::kFault) {
        // a void trial: the data cannot be trusted, so nothing is learned from it
        learner.end_void();
        ended = true;
        fault = true;
        if (const auto why = env.fault(); !why.empty()) warn_void(why);
        break;
      }
      reward = c.reward.alive;
    }
    if (voided || !env_error.empty()) {
      if (voided) sum.interrupted = true;
      if (!env_error.empty()) sum.aborted = env_error;
      voided = true;
      trace.void_trial();
      if (recorder) recorder->void_trial();
      break;
    }
    if (!failed && !ended) learner.end_time_limit();

    TrialRecord rec;
    rec.trial = trial;
    rec.steps = std::min(steps, c.run.success_steps);
    rec.hold_s = rec.steps * dt;
    rec.units_critic = rec.units_actor = learner.units();
    rec.success = !failed && !fault;
    rec.fault = fault;
    const std::int64_t late_now = env.late_periods();
    rec.late_periods = late_now - late_before;
    late_before = late_now;
    std::string row = fmt::format("{},{},{:.2f},{},{},{},{}", rec.trial, rec.steps, rec.hold_s, rec.units_critic,
                                  rec.units_actor, rec.success ? 1 : 0,
                                  fault ? "fault" : (failed ? "failure" : "success"));
    if (paced) row += fmt::format(",{}", rec.late_periods);
    trials_csv.append(row + "\n");
    if (recorder) recorder->end_trial();

    sum.trials = trial;
    sum.steps += steps;
    sum.best_hold_s = std::max(sum.best_hold_s, rec.hold_s);
    sum.units_critic = sum.units_actor = rec.units_critic;
    if (rec.success && sum.first_success == 0) sum.first_success = trial;
    streak = rec.success ? streak + 1 : 0;
    faults_in_a_row = fault ? faults_in_a_row + 1 : 0;
    sum.faults += fault ? 1 : 0;
    sum.late_periods = late_now;
    sum.reached = streak >= c.run.successes_to_stop;
    sum.unit_cap_reached = learner.unit_cap_reached();
    if (sum.unit_cap_reached && !cap_warned) {
      std::fprintf(stderr, "\nvrl: warning: the unit cap learner.max_units = %d was reached at trial %d; no more units are allocated\n",
                   c.learner.max_units, trial);
      cap_warned = true;
    }
    // a safety stop is latched: recovery is explicit (a new run), never the next trial
    if (const auto why = env.safety_stop(); !why.empty()) sum.aborted = fmt::format("safety stop: {}", why);
    if (options.observer != nullptr) options.observer->on_trial(rec, sum);
    if (!sum.aborted.empty()) break;
    if (faults_in_a_row >= kMaxFaultsInARow) {
      sum.aborted = fmt::format("{} trials in a row were void: {}", faults_in_a_row,
                                bad_observation.empty() ? fault_reason(env) : bad_observation);
      break;
    }
    if (c.run.checkpoint_every > 0 && trial % c.run.checkpoint_every == 0) {
      learning::save_model(learner.snapshot(), provenance(sum), (dir / "model.vrlm").string());
    }
  }

  // the hardware first: deactivated at a normal end, e-stopped otherwise
  hardware_stop.normal = sum.aborted.empty() && !voided;
  if (!sum.aborted.empty()) hardware_stop.reason = sum.aborted;
  if (voided && sum.aborted.empty()) hardware_stop.reason = "the run was stopped now by the user";
  hardware_stop.now();
  trials_csv.close();
  if (recorder) recorder->close();
  const learning::LearnedModel kept = voided ? before_trial : learner.snapshot();
  // the units of the model as saved: an --init model's when no trial ended (issue 22 item 19)
  sum.units_critic = sum.units_actor = kept.units();
  learning::save_model(kept, provenance(sum), (dir / "model.vrlm").string());
  write_file_atomically(dir / "trace.csv", trace.csv());
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  auto summary = sum.to_json(c, init_record);
  summary["provenance"] = provenance_json(options.command_line);
  for (const auto& [k, v] : options.summary_extra.items()) summary[k] = v;
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  return sum;
}

RunSummary run_learning(const Config& c, std::shared_ptr<envs::Env> env, const RunOptions& options) {
  if (!env->needs_watchdog()) return run_learning(c, *env, options);
  envs::WatchedEnv watched(std::move(env), c.hardware.safety.call_timeout_s, options.stop_now);
  return run_learning(c, watched, options);
}

}  // namespace vrl::experiment
