// vrl._core: the C++ side of the Python package. Environments, the learning run and the model
// file are the libraries' own (the same code `vrl learn` runs); this file only converts.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vrl/core/build_info.h"
#include "vrl/core/check.h"
#include "vrl/core/fnv1a.h"
#include "vrl/core/rng.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/learning/actor_critic.h"
#include "vrl/learning/model_file.h"
#include "vrl/viewer/live_view.h"
#include "vrl/viewer/observers.h"

namespace py = pybind11;
using namespace vrl;

namespace {

// model files keep centres within 1e6 and mu within 1e6 (model_file.cpp): with |mu s| below
// this, no square of a scaled distance overflows
constexpr double kMaxScaledState = 1e150;

// vrl reports every bad input as core::InputError; Python tells a file's problems (OSError)
// from a bad value (ValueError). These phrases occur only in vrl's messages about files and
// folders; python/test/test_errors.py checks the ones a user meets (a missing, unreadable or
// foreign file or folder, a full disk).
bool is_file_problem(std::string_view m) {
  for (const char* p :
       {"cannot open", "is a folder", "not a regular file", "cannot create", "not writable",
        "cannot write", "writing '", "writing model file", "cannot move", "cannot rename",
        "cannot remove", "cannot list", "already holds files", "holds files vrl does not write",
        "not a folder", "does not exist", "is in use by another vrl process"}) {
    if (m.find(p) != std::string_view::npos) return true;
  }
  return false;
}

[[noreturn]] void raise_value(const std::string& m) {
  PyErr_SetString(PyExc_ValueError, m.c_str());
  throw py::error_already_set();
}

// a config as `vrl learn` builds it: the file (if any), then the overrides in order
experiment::Config load_config(const std::string& path, const std::vector<std::string>& overrides) {
  // the reader refuses a missing file, a folder, a FIFO or a device, saying which it is
  return experiment::load_config(path, overrides);
}

// a shape as NumPy prints it: (2,), (3, 5)
std::string shape_text(const py::array& a) {
  const std::vector<py::ssize_t> dims(a.shape(), a.shape() + a.ndim());
  return fmt::format("({}{})", fmt::join(dims, ", "), dims.size() == 1 ? "," : "");
}

py::array_t<double> to_array(const envs::Observation& o) {
  py::array_t<double> a(4);
  auto* p = a.mutable_data();
  p[0] = o.theta_rad;
  p[1] = o.theta_dot_rad_s;
  p[2] = o.x_m;
  p[3] = o.x_dot_m_s;
  return a;
}

// the last control period of a decision, for step()'s info
class LastSample final : public envs::ControlObserver {
 public:
  void on_control_step(const envs::ControlSample& s) override { last = s; }
  envs::ControlSample last;
};

// One environment with the Gymnasium API's core: the time limit, rewards and seeding on top of
// envs::Env, as run_learning applies them. The Python class vrl.Env wraps it.
class EnvCore {
 public:
  // human: the live view's page shows the environment, paced to real time
  EnvCore(experiment::Config c, bool human) : c_(std::move(c)) {
    if (human) {
      viewer::ViewOptions o;
      o.title = fmt::format("vrl.make(\"{}\")", experiment::to_string(c_.run.env));
      o.scene = viewer::scene_of(c_);
      view_ = std::make_unique<viewer::LiveView>(std::move(o));
      const std::string panel(experiment::to_string(c_.run.env));
      view_trials_ = &view_->observer_for(panel);
      pacer_ = std::make_unique<viewer::Pacer>(1.0, c_.timing.control_dt_s);
      fanout_ = std::make_unique<viewer::ControlFanout>(
          std::initializer_list<envs::ControlObserver*>{&last_, &view_->control_observer_for(panel), pacer_.get()});
    }
    build(c_.run.seed);
  }

  py::tuple reset(std::optional<std::int64_t> seed) {
    need_open();
    if (seed) {
      if (*seed < 0) raise_value(fmt::format("seed must be >= 0 (got {})", *seed));
      // a seeded reset rebuilds the environment, so the sensors' noise restarts as well: the
      // first trial after reset(seed=s) is the first trial of `vrl learn --seed s`
      build(*seed);
    }
    {
      // the world runs without the GIL: other Python threads (another environment) go on
      const Busy busy(*this);
      py::gil_scoped_release release;
      do_reset();
    }
    py::dict info;
    info["x_command_m"] = 0.0;
    info["x_measured_m"] = obs_.x_m;
    info["t_s"] = 0.0;
    return py::make_tuple(to_array(obs_), info);
  }

  py::tuple step(py::handle action) {
    need_open();
    if (!running_)
      throw std::runtime_error("the trial has ended (or not begun): call reset() first");
    const double u = to_action(action);
    envs::StepResult r;
    {
      const Busy busy(*this);
      py::gil_scoped_release release;
      r = do_step(u);
    }
    const bool terminated = r.status == envs::StepStatus::kFailed;
    const bool fault = r.status == envs::StepStatus::kFault;
    const bool truncated = !running_ && !terminated;
    if (!running_ && view_trials_ != nullptr) show_trial_end(r.status);
    py::dict info;
    info["x_command_m"] = last_.last.x_command_m;
    info["x_measured_m"] = last_.last.x_measured_m;
    info["t_s"] = last_.last.t_s;
    info["control_steps"] = r.control_steps;
    if (fault) info["fault"] = std::string(env_->fault());
    const double reward = terminated ? c_.reward.failure : c_.reward.alive;
    return py::make_tuple(to_array(obs_), reward, terminated, truncated, info);
  }

  // Where the environment is, as the calls since its last seeded reset: the seed and every
  // reset and action. Restoring replays them, which gives the same bits because every
  // environment is a function of its seed and its inputs.
  py::bytes get_state() {
    need_open();
    const Busy busy(*this);
    std::string out = fmt::format("{}\nconfig {:016x}\n{}\n{}\n", kStateMagic, config_hash(), seed_, log_.size());
    const auto* p = reinterpret_cast<const char*>(log_.data());
    out.append(p, p + log_.size() * sizeof(double));
    return py::bytes(out);
  }

  void set_state(const py::bytes& state) {
    need_open();
    const auto text = static_cast<std::string>(state);
    std::size_t at = 0;
    const auto line = [&]() -> std::string_view {
      const auto end = text.find('\n', at);
      if (end == std::string::npos) raise_value("state: not a state from Env.get_state() (truncated header)");
      const std::string_view l(text.data() + at, end - at);
      at = end + 1;
      return l;
    };
    if (line() != kStateMagic)
      raise_value(fmt::format("state: not a state from Env.get_state() (no '{}' header)", kStateMagic));
    const auto hash = fmt::format("config {:016x}", config_hash());
    if (const auto h = line(); h != hash) {
      raise_value(fmt::format("state: from an environment of another config ('{}', this one's is '{}')",
                              h.substr(0, 40), hash));
    }
    std::int64_t seed = 0;
    std::size_t n = 0;
    try {
      seed = std::stoll(std::string(line()));
      n = std::stoull(std::string(line()));
    } catch (const std::logic_error&) {
      raise_value("state: not a state from Env.get_state() (a malformed seed or length)");
    }
    if (seed < 0 || n > text.size() || text.size() - at != n * sizeof(double)) {
      raise_value(fmt::format("state: truncated or corrupt ({} bytes of calls for {} calls)", text.size() - at, n));
    }
    std::vector<double> calls(n);
    if (n > 0) std::memcpy(calls.data(), text.data() + at, n * sizeof(double));
    if (n > 0 && !std::isnan(calls[0])) raise_value("state: its first call is an action before any reset");
    for (std::size_t i = 0; i < n; ++i) {
      const double u = calls[i];
      if (!std::isnan(u) && (!std::isfinite(u) || u < u_low() || u > u_high())) {
        raise_value(fmt::format("state: call {} is the action {}, outside the action space [{}, {}]", i, u,
                                u_low(), u_high()));
      }
    }
    const Busy busy(*this);
    py::gil_scoped_release release;
    // replayed without the live view, which shows what happens from here on
    view_paused_ = true;
    build(seed);
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isnan(calls[i])) {
        do_reset();
      } else if (!running_) {
        view_paused_ = false;
        throw core::InputError(fmt::format(
            "state: call {} is an action after its trial ended (not a state from Env.get_state()); "
            "call reset() before the next step",
            i));
      } else {
        do_step(calls[i]);
      }
    }
    view_paused_ = false;
    env_->set_observer(fanout_ ? static_cast<envs::ControlObserver*>(fanout_.get()) : &last_);
  }

  // the last observation, the hand's commanded position and whether a trial runs, for render()
  py::tuple frame() const {
    need_open();
    return py::make_tuple(to_array(obs_), last_.last.x_command_m, running_);
  }
  std::string url() const { return view_ ? view_->url() : std::string(); }
  py::dict scene() const {
    const auto sc = viewer::scene_of(c_);
    py::dict d;
    d["x_max_m"] = sc.x_max_m;
    d["theta_max_deg"] = sc.theta_max_deg;
    d["pole_length_m"] = sc.pole_length_m;
    return d;
  }

  void close() {
    env_.reset();
    view_.reset();
  }
  double u_low() const { return c_.learner.u_bias_m - c_.learner.u_max_m; }
  double u_high() const { return c_.learner.u_bias_m + c_.learner.u_max_m; }
  const experiment::Config& config() const { return c_; }

 private:
  // an environment is one thread's at a time: a second thread's call is refused, never raced
  struct Busy {
    explicit Busy(EnvCore& e) : env(e) {
      if (env.busy_.exchange(true)) throw std::runtime_error("the environment is in use by another thread");
    }
    ~Busy() { env.busy_.store(false); }
    Busy(const Busy&) = delete;
    Busy& operator=(const Busy&) = delete;
    EnvCore& env;
  };
  static constexpr std::string_view kStateMagic = "vrl-env-state 1";
  // a reset in the log of calls: every logged action is finite
  static constexpr double kResetCall = std::numeric_limits<double>::quiet_NaN();

  // the config's hash but its seed, which a seeded reset changes
  std::uint64_t config_hash() const {
    auto c = c_;
    c.run.seed = 0;
    const auto t = experiment::to_toml(c);
    return core::fnv1a(t.data(), t.size());
  }
  void build(std::int64_t seed) {
    c_.run.seed = seed;
    env_ = experiment::make_env(c_);
    env_->set_observer(fanout_ && !view_paused_ ? static_cast<envs::ControlObserver*>(fanout_.get()) : &last_);
    // the streams run_learning draws: the environment's is the master's first split
    core::Rng master(static_cast<std::uint64_t>(seed));
    env_rng_ = master.split();
    running_ = false;
    trial_ = 0;
    seed_ = seed;
    log_.clear();
  }
  void do_reset() {
    last_.last = envs::ControlSample{};
    obs_ = env_->reset(env_rng_);
    steps_ = 0;
    running_ = true;
    ++trial_;
    // room for the longest episode (a decision takes at least one control step), so that no
    // step reallocates the log; it grows, doubling, only here
    const std::size_t room = static_cast<std::size_t>(c_.run.success_steps) + 1;
    if (log_.capacity() - log_.size() < room) log_.reserve(std::max(2 * log_.capacity(), log_.size() + room));
    log_.push_back(kResetCall);
  }
  envs::StepResult do_step(double u) {
    if (view_trials_ != nullptr && !view_paused_) view_trials_->on_decision(trial_, obs_, learning::Decision{.u_m = u});
    const auto r = env_->step(u, env_rng_);
    log_.push_back(u);
    obs_ = r.obs;
    steps_ += r.control_steps;
    // as in run_learning: a success once the time limit of run.success_steps is held
    const bool terminated = r.status == envs::StepStatus::kFailed;
    const bool fault = r.status == envs::StepStatus::kFault;
    running_ = !terminated && !fault && steps_ < c_.run.success_steps;
    return r;
  }
  // the trial's row in the live view's table and curves
  void show_trial_end(envs::StepStatus status) {
    experiment::TrialRecord rec;
    rec.trial = trial_;
    rec.steps = steps_;
    rec.hold_s = steps_ * c_.timing.control_dt_s;
    rec.success = status == envs::StepStatus::kRunning;
    rec.fault = status == envs::StepStatus::kFault;
    summary_.trials = trial_;
    summary_.steps += steps_;
    summary_.best_hold_s = std::max(summary_.best_hold_s, rec.hold_s);
    if (rec.success && summary_.first_success == 0) summary_.first_success = trial_;
    view_trials_->on_trial(rec, summary_);
  }
  void need_open() const {
    if (!env_) throw std::runtime_error("the environment is closed");
  }
  double to_action(py::handle action) const {
    double u = 0.0;
    if (PyFloat_Check(action.ptr()) || PyLong_Check(action.ptr())) {
      u = PyFloat_AsDouble(action.ptr());
      if (u == -1.0 && PyErr_Occurred()) {
        PyErr_Clear();  // an int too large for a double
        raise_value("action u is too large for a double");
      }
    } else {
      // anything array-like of one element, as Box(shape=(1,)).sample() gives
      // numpy would read None as NaN and "0.1" as a number: neither is an action
      py::array_t<double> a;
      const bool numeric = !action.is_none() && !PyUnicode_Check(action.ptr()) &&
                           !PyBytes_Check(action.ptr()) &&
                           (a = py::array_t<double, py::array::forcecast>::ensure(action));
      if (!numeric || a.size() != 1 || a.ndim() > 1) {
        raise_value(fmt::format(
            "action must be a number or an array of shape (1,) (the move u in m), got {}",
            numeric ? "shape " + shape_text(a)
                    : std::string(py::str(py::type::handle_of(action).attr("__name__")))));
      }
      u = *static_cast<const double*>(a.data());
    }
    if (!std::isfinite(u)) raise_value(fmt::format("action u must be finite (got {})", u));
    if (u < u_low() || u > u_high()) {
      raise_value(
          fmt::format("action u = {} m is outside the action space [{}, {}] "
                      "(learner.u_bias_m -/+ learner.u_max_m)",
                      u, u_low(), u_high()));
    }
    return u;
  }

  experiment::Config c_;
  // the live view (render_mode "human") outlives the environment that feeds it
  std::unique_ptr<viewer::LiveView> view_;
  experiment::RunObserver* view_trials_ = nullptr;
  std::unique_ptr<viewer::Pacer> pacer_;
  std::unique_ptr<viewer::ControlFanout> fanout_;
  experiment::RunSummary summary_;
  std::unique_ptr<envs::Env> env_;
  core::Rng env_rng_;
  LastSample last_;
  envs::Observation obs_;
  int steps_ = 0;
  int trial_ = 0;
  bool running_ = false;
  bool view_paused_ = false;
  std::int64_t seed_ = 0;
  std::vector<double> log_;
  std::atomic<bool> busy_{false};
};

// Calls the Python callback after every trial and watches for Ctrl-C, with the GIL released
// in between: as the CLI, a first KeyboardInterrupt ends the run after the current trial, a
// second at once (the trial in progress void).
class PyObserver final : public experiment::RunObserver {
 public:
  explicit PyObserver(py::object callback) : callback_(std::move(callback)) {}

  void on_trial(const experiment::TrialRecord& r, const experiment::RunSummary&) override {
    py::gil_scoped_acquire gil;
    if (!check_signals() || callback_.is_none() || error_) return;
    py::dict row;
    row["trial"] = r.trial;
    row["steps"] = r.steps;
    // the row as trials.csv has it (and pandas reads it): hold_s with its two decimals, success 0/1
    row["hold_s"] = std::stod(fmt::format("{:.2f}", r.hold_s));
    row["units_critic"] = r.units_critic;
    row["units_actor"] = r.units_actor;
    row["success"] = r.success ? 1 : 0;
    row["end"] = r.fault ? "fault" : (r.success ? "success" : "failure");
    try {
      callback_(row);
    } catch (py::error_already_set& e) {
      // the run ends with its files complete; the error is raised once it has
      error_.emplace(std::move(e));
      stop.store(true);
    }
  }
  void on_decision(int, const envs::Observation&, const learning::Decision&) override {
    // a few times a second of a fast run: the GIL is not taken every decision
    if (++decisions_ % 2048 != 0) return;
    py::gil_scoped_acquire gil;
    check_signals();
  }
  // with the GIL held, after the run
  void raise_pending() {
    if (error_) {
      auto e = std::move(*error_);
      error_.reset();
      throw e;
    }
  }

  std::atomic<bool> stop{false}, stop_now{false};

 private:
  bool check_signals() {
    if (PyErr_CheckSignals() == 0) return true;
    py::error_already_set e;
    if (stop.load()) stop_now.store(true);
    stop.store(true);
    if (!error_) error_.emplace(std::move(e));
    return false;
  }

  py::object callback_;
  std::optional<py::error_already_set> error_;
  unsigned decisions_ = 0;
};

// vrl learn's run, as apps/cli/cmd_learn.cpp builds it; returns nothing: the summary is the
// summary.json it wrote, read by the Python side
void learn(const std::string& config_path, const std::vector<std::string>& overrides,
           const std::string& out, const std::string& init, bool force, py::object callback,
           const std::string& command_line) {
  const auto config = load_config(config_path, overrides);
  auto env = experiment::make_env(config);
  if (force && !init.empty()) {
    const auto init_dir = std::filesystem::weakly_canonical(init).parent_path();
    if (init_dir == std::filesystem::weakly_canonical(out)) {
      throw core::InputError(
          fmt::format("init '{}' is in out '{}', which force would empty first; "
                      "copy the model elsewhere or choose another out",
                      init, out));
    }
  }
  const auto out_lock = experiment::claim_run_dir(out, force);  // held for the run
  PyObserver observer(std::move(callback));
  experiment::RunOptions opt;
  opt.out_dir = out;
  opt.init_model = init;
  opt.observer = &observer;
  opt.stop = &observer.stop;
  opt.stop_now = &observer.stop_now;
  opt.command_line = command_line;
  {
    py::gil_scoped_release release;
    experiment::run_learning(config, *env, opt);
  }
  observer.raise_pending();
}

// A loaded model file with the learner parameters its action needs (u_max, u_bias, sigmoid).
class PyModel {
 public:
  PyModel(const std::string& path, const experiment::Config& c) : params_(c.learner), path_(path) {
    auto loaded = learning::load_model(path);
    kind_ = loaded.kind;
    linear_ = loaded.linear;
    lqr_ = loaded.lqr;
    model_ = std::move(loaded.model);
    if (kind_ != learning::LearnerKind::kActorCritic) model_.basis = learning::GaussianBasis(params_.mu);
    header_ = loaded.header.dump();
    scratch_.resize(static_cast<std::size_t>(model_.size()));
  }
  std::string kind() const { return std::string(learning::to_string(kind_)); }
  py::array_t<double> gains() const {
    py::array_t<double> a(learning::kStateDim);
    const auto& k = kind_ == learning::LearnerKind::kLqr ? lqr_.gains : linear_.gains;
    for (int j = 0; j < learning::kStateDim; ++j) a.mutable_data()[j] = k[j];
    return a;
  }

  py::array_t<double> value(const py::object& states) { return eval(states, false); }
  py::array_t<double> action(const py::object& states) { return eval(states, true); }
  int units() const { return model_.size(); }
  const std::string& header() const { return header_; }
  py::array_t<double> centres() const {
    py::array_t<double> a({model_.size(), learning::kStateDim});
    auto r = a.mutable_unchecked<2>();
    for (int k = 0; k < model_.size(); ++k) {
      const auto c = model_.basis.centre(k);
      for (int j = 0; j < learning::kStateDim; ++j) r(k, j) = c[j];
    }
    return a;
  }
  py::array_t<double> weights(bool actor) const {
    const auto& w = actor ? model_.w : model_.v;
    return py::array_t<double>(static_cast<py::ssize_t>(w.size()), w.data());
  }
  std::array<double, 4> mu() const { return model_.basis.mu(); }

 private:
  py::array_t<double> eval(const py::object& states, bool act) {
    // a copy as C-ordered doubles when it is anything else: the values are read as given
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(states);
    if (!a || a.ndim() != 2 || a.shape(1) != learning::kStateDim) {
      raise_value("states must be an (N, 4) array of (theta, theta_dot, x, x_dot), or one state of shape (4,), got " +
                  (a ? "shape " + shape_text(a) : std::string("no array")));
    }
    const auto n = a.shape(0);
    const auto in = a.unchecked<2>();
    // the basis squares mu_j (s_j - c_j): beyond this bound the sum of squares would overflow
    // and the evaluation abort, since no learner state comes near it
    const auto& mu = model_.basis.mu();
    for (py::ssize_t i = 0; i < n; ++i) {
      for (int j = 0; j < learning::kStateDim; ++j) {
        const double x = in(i, j);
        if (!std::isfinite(x))
          raise_value(fmt::format("states[{}, {}] is not finite ({})", i, j, x));
        if (!(std::abs(mu[j] * x) <= kMaxScaledState)) {
          raise_value(fmt::format(
              "states[{}, {}] = {} is too far out for the basis (|mu * s| must be <= {})", i, j, x,
              kMaxScaledState));
        }
      }
    }
    if (kind_ != learning::LearnerKind::kActorCritic && !act) {
      raise_value(fmt::format("model file '{}' is a '{}' learner's, which has no critic V(s): value() needs an "
                              "actor_critic model",
                              path_, learning::to_string(kind_)));
    }
    py::array_t<double> out(n);
    auto* o = out.mutable_data();
    if (kind_ == learning::LearnerKind::kLinear) {
      // the policy without the search's perturbation, as the linear learner's action
      for (py::ssize_t i = 0; i < n; ++i) {
        const learning::State s{in(i, 0), in(i, 1), in(i, 2), in(i, 3)};
        o[i] = learning::linear_action(linear_, params_.mu, params_.u_max_m, params_.u_bias_m, s);
      }
      return out;
    }
    if (kind_ == learning::LearnerKind::kLqr) {
      // the fitted model's feedback without exploration, as the model-based learner acts
      for (py::ssize_t i = 0; i < n; ++i) {
        const learning::State s{in(i, 0), in(i, 1), in(i, 2), in(i, 3)};
        o[i] = learning::lqr_action(lqr_, params_.mu, params_.u_max_m, params_.u_bias_m, s);
      }
      return out;
    }
    const auto g = parse_sigmoid();
    for (py::ssize_t i = 0; i < n; ++i) {
      const learning::State s{in(i, 0), in(i, 1), in(i, 2), in(i, 3)};
      if (!act) {
        o[i] = learning::value(model_, s, scratch_.data());
      } else {
        // eq. (8) without the exploration noise, as ActorCritic::decide computes u
        const double drive = learning::actor_drive(model_, s, scratch_.data());
        o[i] = params_.u_max_m * learning::squash(g, drive) + params_.u_bias_m;
      }
    }
    return out;
  }
  learning::Sigmoid parse_sigmoid() const { return params_.sigmoid; }

  learning::LearnerParams params_;
  std::string path_;
  learning::LearnerKind kind_ = learning::LearnerKind::kActorCritic;
  learning::LinearPolicy linear_;
  learning::LqrModel lqr_;
  learning::Model model_;
  std::string header_;
  learning::AlignedVector scratch_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "vrl's C++ core; use the vrl package";
  m.attr("__version__") = std::string(core::version());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const core::InputError& e) {
      PyErr_SetString(is_file_problem(e.what()) ? PyExc_OSError : PyExc_ValueError, e.what());
    }
  });

  py::class_<experiment::Config>(m, "Config")
      .def_property_readonly("env", [](const experiment::Config& c) { return std::string(experiment::to_string(c.run.env)); })
      .def_property_readonly("seed", [](const experiment::Config& c) { return c.run.seed; })
      .def_property_readonly("control_dt_s",
                             [](const experiment::Config& c) { return c.timing.control_dt_s; })
      .def_property_readonly("decision_dt_s",
                             [](const experiment::Config& c) { return c.timing.decision_dt_s; })
      .def_property_readonly("success_steps",
                             [](const experiment::Config& c) { return c.run.success_steps; })
      .def("toml", [](const experiment::Config& c) { return experiment::to_toml(c); });
  m.def("load_config", &load_config, py::arg("path"), py::arg("overrides"));
  m.def("config_from_text", [](const std::string& text) { return experiment::config_from_text(text, "the pickled environment's config"); },
        py::arg("text"));

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init<experiment::Config, bool>(), py::arg("config"), py::arg("human") = false)
      .def("reset", &EnvCore::reset, py::arg("seed") = py::none())
      .def("step", &EnvCore::step, py::arg("action"))
      .def("close", &EnvCore::close)
      .def("get_state", &EnvCore::get_state)
      .def("set_state", &EnvCore::set_state, py::arg("state"))
      .def("frame", &EnvCore::frame)
      .def_property_readonly("url", &EnvCore::url)
      .def_property_readonly("scene", &EnvCore::scene)
      .def_property_readonly("u_low", &EnvCore::u_low)
      .def_property_readonly("u_high", &EnvCore::u_high)
      .def_property_readonly("config", &EnvCore::config);

  m.def("learn", &learn, py::arg("config"), py::arg("overrides"), py::arg("out"), py::arg("init"),
        py::arg("force"), py::arg("callback"), py::arg("command_line") = std::string());

  py::class_<PyModel>(m, "ModelCore")
      .def(py::init<const std::string&, const experiment::Config&>())
      .def("value", &PyModel::value)
      .def("action", &PyModel::action)
      .def_property_readonly("units", &PyModel::units)
      .def_property_readonly("kind", &PyModel::kind)
      .def_property_readonly("gains", &PyModel::gains)
      .def_property_readonly("header", &PyModel::header)
      .def_property_readonly("centres", &PyModel::centres)
      .def_property_readonly("critic_weights", [](const PyModel& p) { return p.weights(false); })
      .def_property_readonly("actor_weights", [](const PyModel& p) { return p.weights(true); })
      .def_property_readonly("mu", &PyModel::mu);
}
