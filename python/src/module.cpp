// vrl._core: the C++ side of the Python package. Environments, the learning run and the model
// file are the libraries' own (the same code `vrl learn` runs); this file only converts.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vrl/core/build_info.h"
#include "vrl/core/check.h"
#include "vrl/core/rng.h"
#include "vrl/experiment/config.h"
#include "vrl/experiment/learn.h"
#include "vrl/learning/actor_critic.h"
#include "vrl/learning/model_file.h"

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
  explicit EnvCore(experiment::Config c) : c_(std::move(c)) { build(c_.run.seed); }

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
      obs_ = env_->reset(env_rng_);
    }
    steps_ = 0;
    running_ = true;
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
      r = env_->step(u, env_rng_);
    }
    obs_ = r.obs;
    steps_ += r.control_steps;
    const bool terminated = r.status == envs::StepStatus::kFailed;
    const bool fault = r.status == envs::StepStatus::kFault;
    // as in run_learning: a success once the time limit of run.success_steps is held
    const bool truncated = !terminated && (fault || steps_ >= c_.run.success_steps);
    running_ = !terminated && !truncated;
    py::dict info;
    info["x_command_m"] = last_.last.x_command_m;
    info["x_measured_m"] = last_.last.x_measured_m;
    info["t_s"] = last_.last.t_s;
    info["control_steps"] = r.control_steps;
    if (fault) info["fault"] = std::string(env_->fault());
    const double reward = terminated ? c_.reward.failure : c_.reward.alive;
    return py::make_tuple(to_array(obs_), reward, terminated, truncated, info);
  }

  void close() { env_.reset(); }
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
  void build(std::int64_t seed) {
    c_.run.seed = seed;
    env_ = experiment::make_env(c_);
    env_->set_observer(&last_);
    // the streams run_learning draws: the environment's is the master's first split
    core::Rng master(static_cast<std::uint64_t>(seed));
    env_rng_ = master.split();
    running_ = false;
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
  std::unique_ptr<envs::Env> env_;
  core::Rng env_rng_;
  LastSample last_;
  envs::Observation obs_;
  int steps_ = 0;
  bool running_ = false;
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
  PyModel(const std::string& path, const experiment::Config& c) : params_(c.learner) {
    auto loaded = learning::load_model(path);
    model_ = std::move(loaded.model);
    header_ = loaded.header.dump();
    scratch_.resize(static_cast<std::size_t>(model_.size()));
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
    py::array_t<double> out(n);
    auto* o = out.mutable_data();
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

  py::class_<EnvCore>(m, "EnvCore")
      .def(py::init<experiment::Config>())
      .def("reset", &EnvCore::reset, py::arg("seed") = py::none())
      .def("step", &EnvCore::step, py::arg("action"))
      .def("close", &EnvCore::close)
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
      .def_property_readonly("header", &PyModel::header)
      .def_property_readonly("centres", &PyModel::centres)
      .def_property_readonly("critic_weights", [](const PyModel& p) { return p.weights(false); })
      .def_property_readonly("actor_weights", [](const PyModel& p) { return p.weights(true); })
      .def_property_readonly("mu", &PyModel::mu);
}
