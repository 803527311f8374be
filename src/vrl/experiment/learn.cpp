#include "vrl/experiment/learn.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "vrl/core/check.h"
#include "vrl/core/units.h"
#include "vrl/learning/model_file.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

// a file written whole to a temporary name and renamed, so a crash leaves the old one intact
void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw core::InputError(fmt::format("cannot write '{}'", tmp.string()));
    f << text;
    if (!f.flush()) throw core::InputError(fmt::format("failed writing '{}'", tmp.string()));
  }
  fs::rename(tmp, path);
}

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

std::string fault_reason(const envs::Env& env) {
  const auto why = env.fault();
  return why.empty() ? std::string("the environment reported a fault") : std::string(why);
}

learning::State to_state(const envs::Observation& o) {
  return {o.theta_rad, o.theta_dot_rad_s, o.x_m, o.x_dot_m_s};
}

}  // namespace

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
      {"env", c.run.env},
      {"stop_rule", fmt::format("{} consecutive successes of {} steps", c.run.successes_to_stop,
                                c.run.success_steps)},
      {"init_model", init},
      {"faults", faults},
      {"aborted", aborted.empty() ? nlohmann::json(nullptr) : nlohmann::json(aborted)},
      {"format", "vrl-summary/1"},
  };
}

std::unique_ptr<envs::Env> make_env(const Config& c) {
  if (c.run.env == "sim") return std::make_unique<envs::SimEnv>(c.task, c.timing);
  const auto seed = static_cast<std::uint64_t>(c.run.seed);
  if (c.run.env == "virtual") return std::make_unique<envs::VirtualEnv>(c.task, c.timing, c.hardware, seed);
  if (c.run.env == "real") return std::make_unique<envs::RealEnv>(c.task, c.timing, c.hardware, seed);
  throw core::InputError(fmt::format("environment '{}' is not available in this build", c.run.env));
}

RunSummary run_learning(const Config& c, envs::Env& env, const RunOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  const fs::path dir = options.out_dir;
  prepare_out_dir(dir);

  // the initial model and where it came from
  learning::Model initial;
  nlohmann::json init_record = nullptr;
  if (!options.init_model.empty()) {
    auto loaded = learning::load_model(options.init_model);
    initial = std::move(loaded.model);
    init_record = {{"path", options.init_model},
                   {"units", initial.size()},
                   {"provenance", loaded.header.value("provenance", nlohmann::json::object())}};
  }
  learning::ActorCritic learner(c.learner, std::move(initial));

  write_atomically(dir / "config.toml", to_toml(c));
  std::ofstream trials_csv(dir / "trials.csv", std::ios::trunc);
  if (!trials_csv) throw core::InputError(fmt::format("cannot write '{}'", (dir / "trials.csv").string()));
  trials_csv << "trial,steps,hold_s,units_critic,units_actor,success,end\n";

  // separate streams, so that changing the environment does not change exploration
  core::Rng master(static_cast<std::uint64_t>(c.run.seed));
  core::Rng env_rng = master.split();
  core::Rng learner_rng = master.split();

  const double dt = env.control_dt_s();
  TraceRecorder trace(static_cast<std::size_t>(c.run.trace_seconds / dt + 0.5), options.control_observer);
  env.set_observer(&trace);

  const auto provenance = [&](const RunSummary& s) {
    return nlohmann::json{{"env", c.run.env}, {"seed", c.run.seed}, {"trials", s.trials},
                          {"reached", s.reached}, {"init_model", init_record}};
  };

  // with stop_now, the model as the last whole trial left it, for a trial made void
  learning::Model before_trial;
  bool voided = false;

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
    if (options.stop_now != nullptr) before_trial = learner.model();
    learner.begin_trial();
    auto obs = env.reset(env_rng);
    double reward = c.reward.alive;
    int steps = 0;
    bool failed = false;
    bool fault = false;
    bool stop_seen = false;
    const auto trial_start = std::chrono::steady_clock::now();
    while (steps < c.run.success_steps) {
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
      const auto r = env.step(d.u_m, env_rng);
      steps += r.control_steps;
      obs = r.obs;
      if (r.status == envs::StepStatus::kFailed) {
        learner.end_failure(c.reward.failure, to_state(obs));
        failed = true;
        break;
      }
      if (r.status == envs::StepStatus::kFault) {
        // a void trial: the data cannot be trusted, so nothing is learned from it
        learner.end_time_limit();
        fault = true;
        break;
      }
      reward = c.reward.alive;
    }
    if (voided) {
      sum.interrupted = true;
      trace.void_trial();
      break;
    }
    if (!failed && !fault) learner.end_time_limit();

    TrialRecord rec;
    rec.trial = trial;
    rec.steps = std::min(steps, c.run.success_steps);
    rec.hold_s = rec.steps * dt;
    rec.units_critic = rec.units_actor = learner.model().size();
    rec.success = !failed && !fault;
    rec.fault = fault;
    trials_csv << fmt::format("{},{},{:.2f},{},{},{},{}\n", rec.trial, rec.steps, rec.hold_s,
                              rec.units_critic, rec.units_actor, rec.success ? 1 : 0,
                              fault ? "fault" : (failed ? "failure" : "success"));
    trials_csv.flush();

    sum.trials = trial;
    sum.steps += steps;
    sum.best_hold_s = std::max(sum.best_hold_s, rec.hold_s);
    sum.units_critic = sum.units_actor = rec.units_critic;
    if (rec.success && sum.first_success == 0) sum.first_success = trial;
    streak = rec.success ? streak + 1 : 0;
    faults_in_a_row = fault ? faults_in_a_row + 1 : 0;
    sum.faults += fault ? 1 : 0;
    sum.reached = streak >= c.run.successes_to_stop;
    sum.unit_cap_reached = learner.unit_cap_reached();
    if (sum.unit_cap_reached && !cap_warned) {
      std::fprintf(stderr, "\nvrl: warning: the unit cap learner.max_units = %d was reached at trial %d; no more units are allocated\n",
                   c.learner.max_units, trial);
      cap_warned = true;
    }
    if (options.observer != nullptr) options.observer->on_trial(rec, sum);
    if (faults_in_a_row >= kMaxFaultsInARow) {
      sum.aborted = fmt::format("{} trials in a row were void: {}", faults_in_a_row, fault_reason(env));
      break;
    }
    if (c.run.checkpoint_every > 0 && trial % c.run.checkpoint_every == 0) {
      learning::save_model(learner.model(), provenance(sum), (dir / "model.vrlm").string());
    }
  }

  learning::save_model(voided ? before_trial : learner.model(), provenance(sum), (dir / "model.vrlm").string());
  write_atomically(dir / "trace.csv", trace.csv());
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  write_atomically(dir / "summary.json", sum.to_json(c, init_record).dump(2) + "\n");
  env.set_observer(nullptr);
  return sum;
}

}  // namespace vrl::experiment
