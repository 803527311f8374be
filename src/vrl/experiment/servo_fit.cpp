#include "vrl/experiment/servo_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <sstream>
#include <string_view>
#include <utility>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/rng.h"
#include "vrl/core/units.h"
#include "vrl/devices/input_device.h"
#include "vrl/devices/tracker.h"
#include "vrl/envs/spaces.h"

namespace vrl::experiment {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kTraceHeader = "t_s,x_command_m,x_measured_m,theta_deg";

bool parse_double(std::string_view s, double& v) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
}

// the four numbers of one trace row, or false
bool parse_row(std::string_view line, std::array<double, 4>& v) {
  std::size_t start = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const auto comma = line.find(',', start);
    const bool last = i + 1 == v.size();
    if (last != (comma == std::string_view::npos)) return false;
    const auto field = line.substr(start, last ? std::string_view::npos : comma - start);
    if (!parse_double(field, v[i])) return false;
    start = comma + 1;
  }
  return true;
}

// no arm's hand is farther from its home than this: a trace's position beyond it is not one
constexpr double kMaxHandM = 10.0;

// the largest bandwidth the run's physics step integrates accurately (physics::validate)
double bandwidth_limit_hz(double physics_dt_s) { return 0.05 / physics_dt_s; }

struct Range {
  double bw_min, bw_max, z_min, z_max;
  int delay_max;
};

// trace.csv's x_measured_m as the run's space computes it from noise-free readings of a
// simulated hand: the device's or tracker's schedule and latency and the estimator of the run,
// called in the order ArmEnvBase::reset and step call them (warm-up on the held hand first)
class Sensing {
 public:
  explicit Sensing(const Config& c)
      : timing_(c.timing),
        per_period_(core::steps_per(c.timing.physics_dt_s, c.timing.control_dt_s)),
        warmup_periods_(std::max(1, static_cast<int>(std::lround(c.hardware.warmup_s / c.timing.control_dt_s)))),
        hand_z_m_(c.hardware.arm.hand_height_m),
        pole_m_(c.hardware.arm.pole.length_m) {
    envs::HardwareParams hw = c.hardware;
    // noise is zero-mean: the fit averages it out instead of simulating it
    hw.device.noise_std_m = 0.0;
    hw.device.resolution_m = 0.0;
    hw.tracker.noise_std_m = 0.0;
    hw.tracker.dropout_prob = 0.0;
    if (c.run.env == EnvKind::kVirtual) {
      device_.emplace(hw.device);
      virtual_.emplace(c.task, c.timing, hw);
    } else {
      tracker_.emplace(hw.tracker);
      real_.emplace(hw.pendulum_estimator);
    }
  }

  // hand[n]: the hand after physics step n + 1; out[i]: measured at the end of period i
  void measure(const std::vector<double>& hand, double x0_m, std::vector<double>& out) {
    begin();
    const double dt = timing_.control_dt_s, h = timing_.physics_dt_s;
    double last = x0_m;
    for (int p = warmup_periods_; p > 0; --p) {
      const double t0 = -p * dt;
      for (int k = 1; k <= per_period_; ++k) sense(t0 + k * h, x0_m);
      last = read(t0 + dt, last);
    }
    const std::size_t periods = hand.size() / static_cast<std::size_t>(per_period_);
    out.resize(periods);
    double t = 0.0;
    for (std::size_t i = 0; i < periods; ++i) {
      for (int k = 0; k < per_period_; ++k) {
        sense(t + (k + 1) * h, hand[i * static_cast<std::size_t>(per_period_) + static_cast<std::size_t>(k)]);
      }
      t += dt;
      last = read(t, last);
      out[i] = last;
    }
  }

 private:
  void begin() {
    if (device_) {
      device_->deactivate();
      device_->configure();
      device_->activate();
      virtual_->begin(0.0);
    } else {
      tracker_->deactivate();
      tracker_->configure();
      tracker_->activate();
      real_->begin();
    }
  }
  void sense(double t_s, double x_m) {
    if (device_) {
      device_->sample(t_s, x_m, 0.0, hand_z_m_, rng_);
      virtual_->on_reading(device_->latest(t_s));
    } else {
      tracker_->sample(t_s, {{{x_m, 0.0, hand_z_m_}, {x_m, 0.0, hand_z_m_ + pole_m_}}}, rng_);
      while (tracker_->poll(t_s, frame_)) real_->on_frame(frame_);
    }
  }
  // the estimate, or the last one while it is not valid (the run would have ended there)
  double read(double t_s, double last) {
    envs::Observation obs;
    double x = last;
    const bool ok = device_ ? virtual_->measure(t_s, device_->latest(t_s), obs, x) : real_->measure(t_s, obs, x);
    return ok ? x : last;
  }

  envs::TimingParams timing_;
  int per_period_;
  int warmup_periods_;
  double hand_z_m_;
  double pole_m_;
  core::Rng rng_{0};  // draws that the zero noise multiplies away
  std::optional<devices::SimHapticDevice> device_;
  std::optional<envs::VirtualSpace> virtual_;
  std::optional<devices::SimTracker> tracker_;
  std::optional<envs::RealSpace> real_;
  devices::TrackerFrame frame_;
};

// The estimators are linear in the hand (line fits, differences), so the measurement is
// x0 + sum_k w_ik (hand[k] - x0) for period i. The weights are probed once from Sensing with
// combs of unit deviations spaced wider than an estimate reaches back, and checked on a random
// hand; where the check fails (a smoothed estimator reaches back further) Sensing runs on every
// candidate instead, 20 to 50 times as slow.
class Measurement {
 public:
  Measurement(const Config& c, std::size_t periods)
      : sensing_(c), per_(static_cast<std::size_t>(core::steps_per(c.timing.physics_dt_s, c.timing.control_dt_s))) {
    const double h = c.timing.physics_dt_s;
    const int per = static_cast<int>(per_);
    const auto steps = [h](double s) { return static_cast<int>(std::ceil(s / h - 1e-9)); };
    const auto& hw = c.hardware;
    // how far back an estimate can reach, in physics steps: two control periods (the
    // difference estimator's two readings), the latency, the fit window and a reading interval
    const int reach = 2 * per + 2 +
                      (c.run.env == EnvKind::kVirtual
                           ? steps(hw.device.latency_s) + steps(hw.hand_fit.window_s) + steps(1.0 / hw.device.rate_hz)
                           : steps(hw.tracker.latency_s) + (hw.pendulum_estimator.window_frames + 1) * steps(1.0 / hw.tracker.rate_hz));
    const std::size_t n = periods * static_cast<std::size_t>(per);
    const std::size_t span = std::min<std::size_t>(static_cast<std::size_t>(reach), n);
    std::vector<std::vector<std::pair<std::uint32_t, double>>> rows(periods);
    std::vector<double> comb(n), out;
    for (std::size_t phase = 0; phase < span; ++phase) {
      for (std::size_t k = 0; k < n; ++k) comb[k] = k % span == phase ? 1.0 : 0.0;
      sensing_.measure(comb, 0.0, out);
      for (std::size_t i = 0; i < periods; ++i) {
        // the one probed step in the `span` steps up to the end of period i
        const std::size_t end = (i + 1) * static_cast<std::size_t>(per) - 1;
        const std::size_t back = (end + span - phase) % span;
        if (back > end || out[i] == 0.0) continue;
        rows[i].emplace_back(static_cast<std::uint32_t>(end - back), out[i]);
      }
    }
    start_.push_back(0);
    for (const auto& r : rows) {
      for (const auto& [k, w] : r) {
        index_.push_back(k);
        weight_.push_back(w);
      }
      start_.push_back(static_cast<std::uint32_t>(index_.size()));
    }
    // the check: a random hand about a far x0, through both
    core::Rng rng(12345);
    std::vector<double> hand(n), direct, mapped;
    for (auto& x : hand) x = 0.1 + 0.01 * (rng.uniform() - 0.5);
    sensing_.measure(hand, 0.1, direct);
    apply(hand, 0.1, mapped);
    for (std::size_t i = 0; i < periods; ++i) direct_ = direct_ || std::abs(direct[i] - mapped[i]) > 1e-12;
  }

  void operator()(const std::vector<double>& hand, double x0_m, std::vector<double>& out) {
    if (direct_) {
      sensing_.measure(hand, x0_m, out);
    } else {
      apply(hand, x0_m, out);
    }
  }

 private:
  // the periods `hand` covers (a prefix of the trace, or all of it)
  void apply(const std::vector<double>& hand, double x0_m, std::vector<double>& out) const {
    out.resize(hand.size() / per_);
    for (std::size_t i = 0; i < out.size(); ++i) {
      double x = x0_m;
      for (std::uint32_t j = start_[i]; j < start_[i + 1]; ++j) x += weight_[j] * (hand[index_[j]] - x0_m);
      out[i] = x;
    }
  }

  Sensing sensing_;
  std::size_t per_;
  std::vector<std::uint32_t> start_, index_;
  std::vector<double> weight_;
  bool direct_ = false;
};

// sum of squared residuals of one candidate servo against the trace
class Objective {
 public:
  explicit Objective(const ServoTrace& t)
      : trace_(t),
        timing_{t.config.timing.physics_dt_s,
                core::steps_per(t.config.timing.physics_dt_s, t.config.timing.control_dt_s), 0.0},
        measurement_(t.config, t.commands.size()) {}

  // over the first `periods` of the trace (0: all)
  double operator()(double bandwidth_hz, double damping, int delay_steps, std::size_t periods = 0) {
    physics::ServoParams s = trace_.config.hardware.arm.servo;
    s.bandwidth_hz = bandwidth_hz;
    s.damping_ratio = damping;
    s.command_delay_s = delay_steps * timing_.timestep_s;
    const std::span<const physics::HandCommand> all(trace_.commands);
    physics::simulate_servo_hand(s, timing_, trace_.x0_m, periods == 0 ? all : all.first(std::min(periods, all.size())),
                                 hand_);
    measurement_(hand_, trace_.x0_m, x_);
    double sse = 0.0;
    for (std::size_t i = 0; i < x_.size(); ++i) {
      x_[i] -= trace_.measured_m[i];
      sse += x_[i] * x_[i];
    }
    ++calls_;
    return sse;
  }
  /// the last call's residuals, model minus trace
  const std::vector<double>& residuals() const { return x_; }
  int calls() const { return calls_; }

 private:
  const ServoTrace& trace_;
  physics::ServoModelTiming timing_;
  Measurement measurement_;
  std::vector<double> hand_, x_;
  int calls_ = 0;
};

struct Point {
  double log_bw = 0.0, log_z = 0.0, sse = std::numeric_limits<double>::infinity();
};

// Levenberg-Marquardt over (ln bandwidth, ln damping) at a fixed delay, each step clamped to the
// ranges; in logarithms the two are of one scale and stay positive. A stiff servo leaves a
// narrow curved valley (the trace fixes about bandwidth / damping, the rest only weakly), along
// which Nelder-Mead stalls and a Gauss-Newton step walks. `jtj` gets J^T J at the result.
Point levenberg_marquardt(Objective& f, const Range& r, int delay, Point p, std::array<double, 3>* jtj = nullptr) {
  const std::array<double, 2> lo{std::log(r.bw_min), std::log(r.z_min)};
  const std::array<double, 2> hi{std::log(r.bw_max), std::log(r.z_max)};
  std::vector<double> r0, r1, r2;
  const auto run = [&](double lb, double lz, std::vector<double>& res) {
    const double sse = f(std::exp(lb), std::exp(lz), delay);
    res = f.residuals();
    return sse;
  };
  p.log_bw = std::clamp(p.log_bw, lo[0], hi[0]);
  p.log_z = std::clamp(p.log_z, lo[1], hi[1]);
  p.sse = run(p.log_bw, p.log_z, r0);
  double lambda = 1e-3;
  std::array<double, 3> a{};  // J^T J: [0][0], [0][1], [1][1]
  for (int iter = 0; iter < 100; ++iter) {
    // forward differences, stepping inward at an upper bound
    constexpr double kStep = 1e-4;
    const double db = p.log_bw + kStep <= hi[0] ? kStep : -kStep;
    const double dz = p.log_z + kStep <= hi[1] ? kStep : -kStep;
    run(p.log_bw + db, p.log_z, r1);
    run(p.log_bw, p.log_z + dz, r2);
    a = {0.0, 0.0, 0.0};
    double g0 = 0.0, g1 = 0.0;
    for (std::size_t i = 0; i < r0.size(); ++i) {
      const double j0 = (r1[i] - r0[i]) / db, j1 = (r2[i] - r0[i]) / dz;
      a[0] += j0 * j0;
      a[1] += j0 * j1;
      a[2] += j1 * j1;
      g0 += j0 * r0[i];
      g1 += j1 * r0[i];
    }
    bool improved = false;
    double moved = 0.0;
    while (lambda < 1e10) {
      const double m00 = a[0] * (1.0 + lambda), m11 = a[2] * (1.0 + lambda), det = m00 * m11 - a[1] * a[1];
      if (!(det > 0.0)) {
        lambda *= 4.0;
        continue;
      }
      Point c;
      c.log_bw = std::clamp(p.log_bw - (m11 * g0 - a[1] * g1) / det, lo[0], hi[0]);
      c.log_z = std::clamp(p.log_z - (m00 * g1 - a[1] * g0) / det, lo[1], hi[1]);
      c.sse = run(c.log_bw, c.log_z, r1);
      if (c.sse < p.sse) {
        moved = std::abs(c.log_bw - p.log_bw) + std::abs(c.log_z - p.log_z);
        const double gain = (p.sse - c.sse) / p.sse;
        p = c;
        std::swap(r0, r1);
        lambda = std::max(lambda / 3.0, 1e-9);
        improved = gain > 1e-12;
        break;
      }
      lambda *= 4.0;
    }
    if (!improved || moved < 1e-8) break;
  }
  if (jtj != nullptr) *jtj = a;
  return p;
}

[[noreturn]] void trace_error(const fs::path& file, const std::string& what) {
  throw core::InputError(fmt::format("'{}': {}", file.string(), what));
}

// a float TOML reads as a float ("30.0", not "30")
std::string toml_float(double v) {
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

void validate(const ServoFitOptions& o) {
  const auto finite = [](double v) { return std::isfinite(v); };
  core::require(o.bandwidth_min_hz > 0.0 && finite(o.bandwidth_min_hz), "fit.bandwidth_min_hz", "> 0",
                o.bandwidth_min_hz);
  core::require(o.bandwidth_max_hz == 0.0 || (o.bandwidth_max_hz > o.bandwidth_min_hz && finite(o.bandwidth_max_hz)),
                "fit.bandwidth_max_hz", "0 (the physics step's limit) or > fit.bandwidth_min_hz",
                o.bandwidth_max_hz);
  core::require(o.damping_min > 0.0 && finite(o.damping_min), "fit.damping_min", "> 0", o.damping_min);
  core::require(o.damping_max > o.damping_min && o.damping_max <= 10.0, "fit.damping_max",
                "in (fit.damping_min, 10]", o.damping_max);
  core::require(o.delay_max_s >= 0.0 && o.delay_max_s <= 1.0, "fit.delay_max_s", "in [0, 1]", o.delay_max_s);
  core::require(o.min_samples >= 10, "fit.min_samples", ">= 10", o.min_samples);
  core::require(o.min_motion_m >= 0.0 && finite(o.min_motion_m), "fit.min_motion_m", ">= 0", o.min_motion_m);
}

ServoTrace read_servo_trace(const fs::path& run_dir, const ServoFitOptions& o) {
  validate(o);
  std::error_code ec;
  if (!fs::is_directory(run_dir, ec)) {
    throw core::InputError(fmt::format("run folder '{}' not found", run_dir.string()));
  }
  const fs::path config_file = run_dir / "config.toml";
  const fs::path trace_file = run_dir / "trace.csv";
  for (const auto& f : {config_file, trace_file}) {
    if (!fs::is_regular_file(f, ec)) {
      throw core::InputError(fmt::format("'{}' not found: fit-servo needs the folder of a vrl learn run", f.string()));
    }
  }
  ServoTrace t;
  t.config = load_run_config(config_file.string());
  if (t.config.run.env == EnvKind::kSim) {
    throw core::InputError(fmt::format(
        "'{}': run.env is \"sim\", the ideal arm, which has no servo to fit; record the arm in "
        "virtual space (vrl learn --env virtual)", config_file.string()));
  }

  std::ifstream in(trace_file, std::ios::binary);
  if (!in) trace_error(trace_file, "cannot be read");
  std::string line;
  if (!std::getline(in, line) || line != kTraceHeader) {
    trace_error(trace_file, fmt::format("line 1 must be the header '{}'", kTraceHeader));
  }
  const double dt = t.config.timing.control_dt_s;
  std::vector<double> x_cmd;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    std::array<double, 4> v{};
    if (!parse_row(line, v)) {
      trace_error(trace_file, fmt::format("line {}: expected 4 comma-separated finite numbers ({}), got '{}'",
                                          n, kTraceHeader, line.substr(0, 80)));
    }
    // one trial from its start: period k ends at (k + 1) dt, and t_s is written to 0.01 s
    const double want = static_cast<double>(x_cmd.size() + 1) * dt;
    if (std::abs(v[0] - want) > 0.005 + 1e-9) {
      trace_error(trace_file, fmt::format("line {}: t_s = {} where the trial's next control period ends at "
                                          "{:.3f} s (control period {} s): not one trial's consecutive periods",
                                          n, v[0], want, dt));
    }
    for (const int k : {1, 2}) {
      if (std::abs(v[static_cast<std::size_t>(k)]) > kMaxHandM) {
        trace_error(trace_file, fmt::format("line {}: {} = {} m is not a hand position (at most {} m from home)", n,
                                            k == 1 ? "x_command_m" : "x_measured_m", v[static_cast<std::size_t>(k)],
                                            kMaxHandM));
      }
    }
    x_cmd.push_back(v[1]);
    t.measured_m.push_back(v[2]);
  }
  if (in.bad()) trace_error(trace_file, "reading failed");
  // the last period's velocity needs the next set point, which is not recorded
  const int usable = static_cast<int>(x_cmd.size()) - 1;
  if (usable < o.min_samples) {
    trace_error(trace_file, fmt::format("{} control periods, too short to fit: the fit needs at least {} "
                                        "({:.2f} s); the trace holds the first run.trace_seconds of the last "
                                        "trial, so record a run whose last trial lasts longer",
                                        x_cmd.size(), o.min_samples + 1, (o.min_samples + 1) * dt));
  }
  t.measured_m.pop_back();
  t.commands.resize(static_cast<std::size_t>(usable));
  for (std::size_t i = 0; i < t.commands.size(); ++i) {
    t.commands[i] = {x_cmd[i], (x_cmd[i + 1] - x_cmd[i]) / dt, 0.0};
  }
  t.x0_m = x_cmd.front();
  const auto [lo, hi] = std::minmax_element(x_cmd.begin(), x_cmd.end());
  if (*hi - *lo < o.min_motion_m) {
    trace_error(trace_file, fmt::format("no motion to fit: the commanded hand moves over {:.3f} mm, less than "
                                        "{:.3f} mm", (*hi - *lo) * 1e3, o.min_motion_m * 1e3));
  }
  return t;
}

ServoFit fit_servo(const ServoTrace& trace, const ServoFitOptions& o) {
  validate(o);
  validate(trace.config);
  if (trace.config.run.env == EnvKind::kSim) {
    throw core::InputError("fit-servo: run.env is \"sim\", the ideal arm, which has no servo to fit");
  }
  VRL_CHECK(trace.commands.size() == trace.measured_m.size());
  if (trace.commands.empty()) throw core::InputError("fit-servo: the trace holds no samples");
  for (std::size_t i = 0; i < trace.commands.size(); ++i) {
    const auto& c = trace.commands[i];
    const double m = trace.measured_m[i];
    if (!std::isfinite(c.x_m) || !std::isfinite(c.xdot_m_s) || !std::isfinite(m) || std::abs(c.x_m) > kMaxHandM ||
        std::abs(m) > kMaxHandM) {
      throw core::InputError(fmt::format("fit-servo: sample {} of the trace is not a hand's (set point {} m at {} m/s, "
                                         "measured {} m; at most {} m from home)",
                                         i + 1, c.x_m, c.xdot_m_s, m, kMaxHandM));
    }
  }
  const double h = trace.config.timing.physics_dt_s;
  const double limit = bandwidth_limit_hz(h);
  const Range r{o.bandwidth_min_hz, o.bandwidth_max_hz == 0.0 ? limit : o.bandwidth_max_hz, o.damping_min,
                o.damping_max, static_cast<int>(std::floor(o.delay_max_s / h + 1e-9))};
  if (r.bw_max > limit) {
    throw core::InputError(fmt::format("fit.bandwidth_max_hz must be <= 0.05 / timing.physics_dt_s = {} (got {})",
                                       limit, r.bw_max));
  }
  if (r.bw_min >= r.bw_max) {
    throw core::InputError(fmt::format("fit.bandwidth_min_hz must be < {} Hz (got {})", r.bw_max, r.bw_min));
  }
  Objective f(trace);

  // 1. coarse grid over every whole-step delay, on the first 10 s of the trace (enough to tell
  // the basins apart): the best bandwidth and damping cell and its error for each delay
  constexpr int kBw = 12, kZ = 7;
  constexpr std::size_t kGridPeriods = 500;
  std::vector<Point> profile(static_cast<std::size_t>(r.delay_max + 1));
  for (int d = 0; d <= r.delay_max; ++d) {
    Point& best_d = profile[static_cast<std::size_t>(d)];
    for (int i = 0; i < kBw; ++i) {
      const double lb = std::log(r.bw_min) + (std::log(r.bw_max) - std::log(r.bw_min)) * i / (kBw - 1);
      for (int j = 0; j < kZ; ++j) {
        const double lz = std::log(r.z_min) + (std::log(r.z_max) - std::log(r.z_min)) * j / (kZ - 1);
        const double sse = f(std::exp(lb), std::exp(lz), d, kGridPeriods);
        if (sse < best_d.sse) best_d = {lb, lz, sse};
      }
    }
  }

  // 2. Levenberg-Marquardt on the whole trace from the three best local minima of that profile
  // over the delay: a delay a step or two off can hide the true basin behind an oscillating one
  std::vector<int> minima;
  for (int d = 0; d <= r.delay_max; ++d) {
    const double e = profile[static_cast<std::size_t>(d)].sse;
    if ((d == 0 || e <= profile[static_cast<std::size_t>(d - 1)].sse) &&
        (d == r.delay_max || e <= profile[static_cast<std::size_t>(d + 1)].sse)) {
      minima.push_back(d);
    }
  }
  std::sort(minima.begin(), minima.end(), [&](int x, int y) {
    return profile[static_cast<std::size_t>(x)].sse < profile[static_cast<std::size_t>(y)].sse;
  });
  minima.resize(std::min<std::size_t>(minima.size(), 3));
  Point best;
  int delay = 0;
  std::vector<Point> refined(profile.size());  // LM's optimum per delay, once known
  const auto refine = [&](int d, const Point& start) {
    Point& p = refined[static_cast<std::size_t>(d)];
    const Point q = levenberg_marquardt(f, r, d, start);
    if (q.sse < p.sse) p = q;
    if (p.sse < best.sse) best = p, delay = d;
    return p;
  };
  for (const int d : minima) refine(d, profile[static_cast<std::size_t>(d)]);

  // 3. the delay one step at a time from the best, while it improves, each step started from
  // its neighbour's optimum and from the grid's cell at that delay
  for (const int dir : {-1, 1}) {
    Point warm = refined[static_cast<std::size_t>(delay)];
    double last = warm.sse;
    for (int d = delay + dir; d >= 0 && d <= r.delay_max; d += dir) {
      refine(d, warm);
      warm = refine(d, profile[static_cast<std::size_t>(d)]);
      if (!(warm.sse < last)) break;
      last = warm.sse;
    }
  }
  // once more from the optimum, for the curvature there: the uncertainties
  std::array<double, 3> a{};
  best = levenberg_marquardt(f, r, delay, best, &a);

  ServoFit fit;
  fit.servo = trace.config.hardware.arm.servo;
  fit.servo.bandwidth_hz = std::exp(best.log_bw);
  fit.servo.damping_ratio = std::exp(best.log_z);
  fit.delay_steps = delay;
  fit.servo.command_delay_s = delay * h;
  fit.samples = static_cast<int>(trace.commands.size());
  fit.rms_residual_m = std::sqrt(best.sse / fit.samples);
  fit.simulations = f.calls();
  // (J^T J)^-1 times the residual variance; in logarithms, so the errors are relative
  const double det = a[0] * a[2] - a[1] * a[1];
  const double var = best.sse / std::max(1, fit.samples - 3);
  if (det > 0.0) {
    fit.bandwidth_rel_sd = std::sqrt(var * a[2] / det);
    fit.damping_rel_sd = std::sqrt(var * a[0] / det);
    fit.correlation = -a[1] / std::sqrt(a[0] * a[2]);
  }
  const auto near = [](double v, double bound) { return std::abs(std::log(v / bound)) < 0.01; };
  if (near(fit.servo.bandwidth_hz, r.bw_min)) fit.at_bounds.push_back(fmt::format("servo.bandwidth_hz (lower bound {} Hz)", r.bw_min));
  if (near(fit.servo.bandwidth_hz, r.bw_max)) fit.at_bounds.push_back(fmt::format("servo.bandwidth_hz (upper bound {} Hz)", r.bw_max));
  if (near(fit.servo.damping_ratio, r.z_min)) fit.at_bounds.push_back(fmt::format("servo.damping_ratio (lower bound {})", r.z_min));
  if (near(fit.servo.damping_ratio, r.z_max)) fit.at_bounds.push_back(fmt::format("servo.damping_ratio (upper bound {})", r.z_max));
  if (r.delay_max > 0 && delay == r.delay_max) {
    fit.at_bounds.push_back(fmt::format("servo.command_delay_s (upper bound {} s)", r.delay_max * h));
  }
  // a fit is written only when every number of it is one
  for (const auto& [name, v] : {std::pair<const char*, double>{"the bandwidth", fit.servo.bandwidth_hz},
                                {"the damping ratio", fit.servo.damping_ratio},
                                {"the RMS residual", fit.rms_residual_m}}) {
    if (!std::isfinite(v)) {
      throw core::InputError(fmt::format("fit-servo: the fit failed: {} came out {}; nothing was written", name, v));
    }
  }
  if (fit.rms_residual_m > kMaxHandM) {
    throw core::InputError(fmt::format("fit-servo: the fit failed: an RMS residual of {} m is no fit; nothing was "
                                       "written", fit.rms_residual_m));
  }
  return fit;
}

double servo_residual_m(const ServoTrace& trace, const physics::ServoParams& servo) {
  validate(trace.config);
  VRL_CHECK(trace.commands.size() == trace.measured_m.size() && !trace.commands.empty());
  ServoTrace t = trace;
  t.config.hardware.arm.servo = servo;
  Objective f(t);
  const double h = t.config.timing.physics_dt_s;
  const int delay = servo.command_delay_s > 0.0 ? core::steps_per(h, servo.command_delay_s) : 0;
  return std::sqrt(f(servo.bandwidth_hz, servo.damping_ratio, delay) / static_cast<double>(t.commands.size()));
}

std::string servo_fit_toml(const ServoFit& fit, const ServoTrace& trace, const std::string& source) {
  const physics::ServoParams& s = fit.servo;
  const envs::TimingParams& t = trace.config.timing;
  // a few digits more than a trace resolves, so that the file reads well
  const auto digits = [](double v, int n) { return toml_float(std::stod(fmt::format("{:.{}g}", v, n))); };
  std::ostringstream out;
  out << fmt::format("# vrl fit-servo {}: the servo fitted to its trace.csv ({} samples of {} s, RMS residual {:.4f} mm).\n",
                     source, fit.samples, t.control_dt_s, fit.rms_residual_m * 1e3);
  out << "# The stand-in arm as this arm: vrl learn --config THIS_FILE (every other setting keeps its default).\n";
  out << "[servo]\n";
  out << "bandwidth_hz = " << digits(s.bandwidth_hz, 5) << "    # fitted\n";
  out << "damping_ratio = " << digits(s.damping_ratio, 4) << "    # fitted\n";
  out << "command_delay_s = " << digits(s.command_delay_s, 9)
      << fmt::format("    # fitted: {} physics steps of {} s (timing.physics_dt_s)\n", fit.delay_steps, t.physics_dt_s);
  out << "feedforward_gain = " << toml_float(s.feedforward_gain) << "    # held fixed: the run's config.toml\n";
  out << "extrapolate_max_s = " << toml_float(s.extrapolate_max_s) << "    # held fixed\n";
  out << "tracking_gain_error = " << toml_float(s.tracking_gain_error) << "    # held fixed\n";
  return out.str();
}

}  // namespace vrl::experiment
