#include "vrl/net/nodes.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>

#include "vrl/core/check.h"
#include "vrl/core/config.h"
#include "vrl/core/units.h"
#include "vrl/envs/arm_envs.h"

namespace vrl::net {

void validate(const experiment::NetParams& n) {
  if (n.clock != "lockstep" && n.clock != "realtime") {
    throw core::InputError("config: net.clock must be \"lockstep\" or \"realtime\" (got \"" + n.clock + "\")");
  }
  if (n.bind_host.empty()) throw core::InputError("config: net.bind_host must not be empty");
  core::require(n.base_port >= 0 && n.base_port <= 65532, "net.base_port", "in [0, 65532]", n.base_port);
  core::require(n.heartbeat_s > 0.0 && n.heartbeat_s <= 10.0, "net.heartbeat_s", "in (0, 10]", n.heartbeat_s);
  core::require(n.reply_timeout_s > 0.0 && n.reply_timeout_s <= 60.0, "net.reply_timeout_s", "in (0, 60]",
                n.reply_timeout_s);
  core::require(n.resume_timeout_s >= 0.0 && n.resume_timeout_s <= 3600.0, "net.resume_timeout_s",
                "in [0, 3600]", n.resume_timeout_s);
  core::require(n.watchdog_s > 0.0 && n.watchdog_s <= 60.0, "net.watchdog_s", "in (0, 60]", n.watchdog_s);
  core::require(n.max_data_age_s > 0.0, "net.max_data_age_s", "> 0", n.max_data_age_s);
  core::require(n.max_data_age_s <= 60.0, "net.max_data_age_s", "in (0, 60]", n.max_data_age_s);
  core::require(std::abs(n.x_min_m) <= 10.0, "net.x_min_m", "in [-10, 10]", n.x_min_m);
  core::require(std::abs(n.x_max_m) <= 10.0, "net.x_max_m", "in [-10, 10]", n.x_max_m);
  core::require(n.x_min_m < n.x_max_m, "net.x_min_m", "< net.x_max_m", n.x_min_m);
  core::require(n.v_max_m_s > 0.0, "net.v_max_m_s", "> 0", n.v_max_m_s);
  core::require(n.v_max_m_s <= 100.0, "net.v_max_m_s", "in (0, 100]", n.v_max_m_s);
  core::require(n.a_max_m_s2 > 0.0, "net.a_max_m_s2", "> 0", n.a_max_m_s2);
  core::require(n.a_max_m_s2 <= 1e4, "net.a_max_m_s2", "in (0, 1e4]", n.a_max_m_s2);
  core::require(n.max_overruns >= 1, "net.max_overruns", ">= 1", n.max_overruns);
  core::require(n.max_overruns <= 1000000, "net.max_overruns", "in [1, 1e6]", n.max_overruns);
  core::require(n.max_message_bytes >= 1024 && n.max_message_bytes <= (1 << 24), "net.max_message_bytes",
                "in [1024, 16777216]", n.max_message_bytes);
}

int port_offset(pb::Role role) {
  switch (role) {
    case pb::ROBOT: return 0;
    case pb::DEVICE: return 1;
    case pb::VIRTUAL: return 2;
    case pb::TRACKER: return 3;
    default: break;
  }
  VRL_CHECK(false && "no node listens in this role");
  return 0;
}

experiment::Config config_from_toml(const std::string& text, const std::string& source,
                                    const std::function<void(experiment::Config&)>& before_validate) {
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw core::InputError(fmt::format("{}: malformed TOML: {}", source, e.description()));
  }
  experiment::Config c;
  core::TomlReader reader(table, source);
  experiment::visit(reader, c);
  reader.reject_unknown_keys();
  if (before_validate) before_validate(c);
  experiment::validate(c);
  validate(c.net);
  return c;
}

// ---------------------------------------------------------------------------------------

EventLog::~EventLog() {
  if (file_ != nullptr) std::fclose(file_);
}

void EventLog::open(const std::string& path) {
  if (file_ != nullptr) std::fclose(file_);
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) throw core::InputError("cannot open the event log '" + path + "': " + std::strerror(errno));
  path_ = path;
}

std::string utc_stamp() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  std::tm tm{};
  gmtime_r(&ts.tv_sec, &tm);
  char buf[40];
  const auto n = std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  VRL_CHECK(n > 0);
  return fmt::format("{}.{:03d}Z", std::string_view(buf, n), static_cast<int>(ts.tv_nsec / 1000000));
}

void EventLog::log(std::string_view cause) {
  std::lock_guard<std::mutex> lock(mu_);
  ++count_;
  // wall-clock UTC, so a line can be set beside other machines' logs (a monotonic clock
  // counts from each machine's boot)
  const std::string t = utc_stamp();
  if (echo_) std::fprintf(stderr, "[%s] %s: %.*s\n", t.c_str(), node_.c_str(), static_cast<int>(cause.size()), cause.data());
  if (file_ != nullptr && write_error_.empty()) {
    const int n = std::fprintf(file_, "[%s] %s: %.*s\n", t.c_str(), node_.c_str(), static_cast<int>(cause.size()),
                               cause.data());
    if (n < 0 || std::fflush(file_) != 0) {
      write_error_ = fmt::format("writing the event log '{}' failed: {}", path_, std::strerror(errno));
    }
  }
}

// ---------------------------------------------------------------------------------------

SetPointGuard::SetPointGuard(const experiment::NetParams& net, double control_dt_s)
    : net_(net), dt_(control_dt_s) {}

void SetPointGuard::reset(double /*home_x_m*/) {
  started_ = false;
  last_period_ = 0;
  last_xdot_ = 0.0;
  must_stop_ = false;
}

std::string SetPointGuard::check(const pb::SetPoint& sp, bool lockstep, double delay_s) {
  must_stop_ = false;
  // sequence: duplicates and old commands are dropped; a gap in lockstep breaks the trial
  if (started_ && sp.period() == last_period_) {
    return fmt::format("duplicated set point for period {} rejected", sp.period());
  }
  if (started_ && sp.period() < last_period_) {
    return fmt::format("out-of-order set point for period {} rejected (period {} already executed)",
                       sp.period(), last_period_);
  }
  must_stop_ = true;
  if (lockstep && started_ && sp.period() != last_period_ + 1) {
    return fmt::format("set point for period {} skips period {}", sp.period(), last_period_ + 1);
  }
  // age: never move on stale data or a command that waited in a queue
  min_delay_ = std::min(min_delay_, delay_s);
  if (!lockstep && delay_s - min_delay_ > net_.watchdog_s) {
    return fmt::format("stale set point for period {}: it arrived {:.3f} s late (watchdog {} s)", sp.period(),
                       delay_s - min_delay_, net_.watchdog_s);
  }
  if (sp.data_age_s() > net_.max_data_age_s) {
    return fmt::format("set point for period {} computed from stale data ({:.3f} s old, limit {} s)", sp.period(),
                       sp.data_age_s(), net_.max_data_age_s);
  }
  if (sp.x_m() < net_.x_min_m || sp.x_m() > net_.x_max_m) {
    return fmt::format("set point x = {:.4f} m outside the workspace [{}, {}] m", sp.x_m(), net_.x_min_m,
                       net_.x_max_m);
  }
  if (std::abs(sp.xdot_m_s()) > net_.v_max_m_s) {
    return fmt::format("set point velocity {:.3f} m/s exceeds the limit {} m/s", sp.xdot_m_s(), net_.v_max_m_s);
  }
  const double accel = (sp.xdot_m_s() - last_xdot_) / dt_;
  if (std::abs(accel) > net_.a_max_m_s2) {
    return fmt::format("set point acceleration {:.2f} m/s^2 exceeds the limit {} m/s^2", accel, net_.a_max_m_s2);
  }
  if (sp.hold() && sp.xdot_m_s() != 0.0) return "a hold set point must have zero velocity";
  must_stop_ = false;
  return {};
}

void SetPointGuard::accept(const pb::SetPoint& sp) {
  started_ = true;
  last_period_ = sp.period();
  last_xdot_ = sp.xdot_m_s();
}

// ---------------------------------------------------------------------------------------

namespace {

// the longest free text (reason, event) a node puts in a reply
constexpr std::size_t kMaxTextBytes = 1024;

// The largest RobotState envelope a session with `n` physics steps per period can send: every
// varint at its widest, the truth arrays full, and an event of the longest text ("refused: the
// arm is ... (" around a bounded cause).
std::size_t robot_reply_bound(int n, bool with_pole) {
  pb::Envelope e;
  e.set_protocol(kProtocolVersion);
  e.set_seq(~std::uint64_t{0});
  e.set_stamp_s(1.0);
  e.set_session(~std::uint64_t{0});
  e.set_reply_to(~std::uint64_t{0});
  auto* s = e.mutable_robot_state();
  s->set_period(std::numeric_limits<std::int64_t>::min());
  s->set_t_s(1.0);
  s->set_hand_x_m(1.0);
  s->set_hand_xdot_m_s(1.0);
  s->set_state(pb::ARM_ESTOPPED);
  s->set_event(std::string(2 * kMaxTextBytes, 'x'));
  s->set_source_stamp_s(1.0);
  s->mutable_truth_t_s()->Resize(n, 1.0);
  s->mutable_truth_x_m()->Resize(n, 1.0);
  s->mutable_truth_z_m()->Resize(n, 1.0);
  if (with_pole) {
    s->mutable_truth_hand_marker_m()->Resize(3 * n, 1.0);
    s->mutable_truth_tip_marker_m()->Resize(3 * n, 1.0);
  }
  return e.ByteSizeLong();
}

std::string_view arm_state_name(pb::ArmState s) {
  switch (s) {
    case pb::ARM_INACTIVE: return "inactive";
    case pb::ARM_ACTIVE: return "active";
    case pb::ARM_STOPPED: return "stopped";
    case pb::ARM_ESTOPPED: return "estopped";
    default: return "unspecified";
  }
}

// a text a peer can make long (a Stop's reason, a config error naming a key) is cut here, so
// that no reply can outgrow the frame limit because of it
std::string bounded(std::string_view text) {
  if (text.size() <= kMaxTextBytes) return std::string(text);
  return std::string(text.substr(0, kMaxTextBytes - 20)) + " ... (cut)";
}

void set_refused(pb::Envelope& reply, std::string_view reason) {
  auto* r = reply.mutable_refused();
  r->set_reason(bounded(reason));
  r->set_protocol_min(kProtocolMinVersion);
  r->set_protocol_max(kProtocolVersion);
}

void set_ack(pb::Envelope& reply, std::string_view state) { reply.mutable_ack()->set_state(std::string(state)); }

std::string body_name(const pb::Envelope& e) {
  const auto* field = pb::Envelope::descriptor()->FindFieldByNumber(static_cast<int>(e.body_case()));
  return field != nullptr ? field->name() : "message";
}

}  // namespace

RobotNode::RobotNode(const experiment::NetParams& local, EventLog& log, std::string own_model_path)
    : local_(local), log_(log), own_model_path_(std::move(own_model_path)) {
  validate(local_);
}

RobotNode::~RobotNode() = default;

std::string RobotNode::open(const pb::Hello& hello) {
  world_.reset();
  try {
    // the node opens only its own model: a client must not make it read a file of its choice
    // (one answer whether the path exists or not, given before validation looks at any file)
    cfg_ = config_from_toml(hello.config_toml(), "the learner's config", [&](experiment::Config& c) {
      const std::string& asked = c.hardware.arm.model_path;
      if (!asked.empty() && asked != own_model_path_) {
        throw core::InputError(fmt::format(
            "arm.model_path '{}' is not this robot node's model (it uses {}); leave arm.model_path empty, or start "
            "the robot node with that model (--set arm.model_path=...)",
            bounded(asked), own_model_path_.empty() ? std::string("the bundled model") : "'" + own_model_path_ + "'"));
      }
      c.hardware.arm.model_path = own_model_path_;
    });
  } catch (const core::InputError& e) {
    return std::string("robot cannot start the run: ") + e.what();
  }
  // the real stage's arm carries the pole, as the embedded RealEnv's does
  with_pole_ = cfg_.run.env == "real";
  physics_per_control_ = core::steps_per(cfg_.timing.physics_dt_s, cfg_.timing.control_dt_s);
  // every RobotState of the session must fit the frames both ends accept: refused here, with
  // the settings to change, rather than found out mid-trial by a reply that cannot be sent
  const std::size_t limit =
      static_cast<std::size_t>(std::min(local_.max_message_bytes, cfg_.net.max_message_bytes));
  const std::size_t need = robot_reply_bound(physics_per_control_, with_pole_);
  if (need > limit) {
    return fmt::format(
        "robot cannot start the run: its replies would take up to {} bytes ({} physics steps of {} s per {} s "
        "control period{}), more than the frame limit of {} bytes (net.max_message_bytes, the smaller of the "
        "learner's and the robot node's); raise timing.physics_dt_s, or net.max_message_bytes on both",
        need, physics_per_control_, cfg_.timing.physics_dt_s, cfg_.timing.control_dt_s,
        with_pole_ ? ", with the pole's marker truth" : "", limit);
  }
  try {
    world_ = std::make_unique<physics::ArmWorld>(envs::arm_params(cfg_.hardware, cfg_.timing, with_pole_));
  } catch (const core::InputError& e) {
    world_.reset();
    return std::string("robot cannot start the run: ") + e.what();
  }
  // the workspace is the robot's own limit, narrowed to what the arm can reach
  experiment::NetParams eff = local_;
  eff.x_min_m = std::max(eff.x_min_m, world_->hand_x_min_m());
  eff.x_max_m = std::min(eff.x_max_m, world_->hand_x_max_m());
  guard_ = std::make_unique<SetPointGuard>(eff, cfg_.timing.control_dt_s);
  local_ = eff;
  lockstep_ = hello.clock() != pb::REALTIME;
  state_ = pb::ARM_INACTIVE;
  return {};
}

void RobotNode::limits(pb::SafetyLimits& out) const {
  out.set_x_min_m(local_.x_min_m);
  out.set_x_max_m(local_.x_max_m);
  out.set_v_max_m_s(local_.v_max_m_s);
  out.set_a_max_m_s2(local_.a_max_m_s2);
  out.set_watchdog_s(local_.watchdog_s);
}

std::string_view RobotNode::state() const { return arm_state_name(state_); }

void RobotNode::controlled_stop(pb::ArmState to, std::string_view cause) {
  // simulation: hold the hand where it is; a real controller decelerates within its limits
  if (world_ != nullptr) {
    const double x = std::clamp(world_->hand_x_m(), world_->hand_x_min_m(), world_->hand_x_max_m());
    world_->command_hand(x, 0.0, 0.0);
  }
  if (state_ == pb::ARM_ESTOPPED) to = pb::ARM_ESTOPPED;  // a stop is only lifted by a new session
  state_ = to;
  event_ = bounded(cause);
  log_.log(fmt::format("safety: {} -> arm {}", cause, arm_state_name(state_)));
}

void RobotNode::stop(std::string_view reason) {
  controlled_stop(pb::ARM_ESTOPPED, fmt::format("stop requested: {}", bounded(reason)));
}

void RobotNode::tick(double now_s) {
  if (state_ == pb::ARM_ACTIVE && now_s - last_command_s_ > local_.watchdog_s) {
    controlled_stop(pb::ARM_STOPPED, fmt::format("watchdog: no set point for {:.3f} s (limit {} s)",
                                                 now_s - last_command_s_, local_.watchdog_s));
  }
}

void RobotNode::handle(const pb::Envelope& req, double now_s, pb::Envelope& reply) {
  if (world_ == nullptr) {
    set_refused(reply, "robot: no run configured");
    return;
  }
  if (req.has_trial_start()) {
    if (state_ == pb::ARM_ESTOPPED) {
      set_refused(reply, "robot: stopped by request (" + event_ + "); open a new session to move again");
      return;
    }
    const auto& ts = req.trial_start();
    try {
      world_->reset(ts.home_x_m(), ts.theta0_rad());
      world_->command_hand(ts.home_x_m());
    } catch (const core::InputError& e) {
      set_refused(reply, std::string("robot: cannot start the trial: ") + e.what());
      return;
    }
    guard_->reset(ts.home_x_m());
    home_x_m_ = ts.home_x_m();
    state_ = pb::ARM_ACTIVE;
    event_.clear();
    last_command_s_ = now_s;
    set_ack(reply, state());
    return;
  }
  if (!req.has_set_point()) {
    set_refused(reply, "robot: does not handle " + body_name(req));
    return;
  }
  const auto& sp = req.set_point();
  auto* out = reply.mutable_robot_state();
  out->Clear();
  out->set_period(sp.period());
  if (state_ != pb::ARM_ACTIVE) {
    // no motion while stopped: report why, once per command
    out->set_event("refused: the arm is " + std::string(state()) + (event_.empty() ? "" : " (" + event_ + ")"));
  } else {
    const std::string cause = guard_->check(sp, lockstep_, now_s - req.stamp_s());
    if (!cause.empty()) {
      if (guard_->must_stop()) {
        controlled_stop(pb::ARM_STOPPED, cause);
      } else {
        log_.log("safety: " + cause);
      }
      out->set_event(cause);
    } else {
      guard_->accept(sp);
      last_command_s_ = now_s;
      const double h = cfg_.timing.physics_dt_s;
      const int n = physics_per_control_;
      out->mutable_truth_t_s()->Reserve(n);
      out->mutable_truth_x_m()->Reserve(n);
      out->mutable_truth_z_m()->Reserve(n);
      if (with_pole_) {
        out->mutable_truth_hand_marker_m()->Reserve(3 * n);
        out->mutable_truth_tip_marker_m()->Reserve(3 * n);
      }
      // warm-up (hold): the hand is held at home and the simulation does not advance
      if (!sp.hold()) world_->command_hand(sp.x_m(), sp.xdot_m_s(), 0.0);
      for (int k = 1; k <= n; ++k) {
        if (!sp.hold()) world_->step(h);
        out->add_truth_t_s(sp.t_s() + k * h);
        out->add_truth_x_m(world_->hand_x_m());
        out->add_truth_z_m(world_->hand_z_m());
        if (with_pole_) {
          for (double v : world_->marker_position(physics::Marker::kHand)) out->add_truth_hand_marker_m(v);
          for (double v : world_->marker_position(physics::Marker::kPoleTip)) out->add_truth_tip_marker_m(v);
        }
      }
    }
  }
  out->set_t_s(sp.t_s() + cfg_.timing.control_dt_s);
  out->set_hand_x_m(world_->hand_x_m());
  out->set_hand_xdot_m_s(world_->hand_xdot_m_s());
  out->set_state(state_);
  out->set_source_stamp_s(monotonic_s());
}

// ---------------------------------------------------------------------------------------

std::string DeviceNode::open(const pb::Hello& hello) {
  try {
    const auto cfg = config_from_toml(hello.config_toml(), "the learner's config");
    device_ = std::make_unique<devices::SimHapticDevice>(cfg.hardware.device);
  } catch (const core::InputError& e) {
    device_.reset();
    return std::string("device cannot start the run: ") + e.what();
  }
  // the embedded run's sensor stream, so that the networked run reproduces it
  rng_ = core::Rng(envs::sensor_seed(hello.run_seed()));
  stopped_ = false;
  return {};
}

std::string_view DeviceNode::state() const {
  if (stopped_) return "stopped";
  if (device_ == nullptr) return "idle";
  return devices::to_string(device_->state());
}

void DeviceNode::stop(std::string_view reason) {
  stopped_ = true;
  if (device_ != nullptr) device_->deactivate();
  log_.log(fmt::format("stop requested: {} -> device stopped", reason));
}

void DeviceNode::handle(const pb::Envelope& req, double /*now_s*/, pb::Envelope& reply) {
  if (device_ == nullptr) {
    set_refused(reply, "device: no run configured");
    return;
  }
  if (stopped_) {
    set_refused(reply, "device: stopped by request; open a new session");
    return;
  }
  if (req.has_trial_start()) {
    // a trial restarts simulated time, so the device restarts its schedule (as VirtualEnv::begin)
    device_->deactivate();
    device_->configure();
    device_->activate();
    set_ack(reply, state());
    return;
  }
  if (!req.has_device_input()) {
    set_refused(reply, "device: does not handle " + body_name(req));
    return;
  }
  const auto& in = req.device_input();
  auto* out = reply.mutable_device_reading();
  out->Clear();
  for (int i = 0; i < in.truth_t_s_size(); ++i) {
    device_->sample(in.truth_t_s(i), in.truth_x_m(i), 0.0, in.truth_z_m(i), rng_);
    // what an estimator at the device's rate sees after each sample
    const auto s = device_->latest(in.truth_t_s(i));
    out->add_stream_t_capture_s(s.t_s);
    out->add_stream_seq(s.seq);
    out->add_stream_x_m(s.x_m);
    out->add_stream_valid(s.valid);
  }
  const auto r = device_->latest(in.t_s());
  out->set_period(in.period());
  out->set_t_capture_s(r.t_s);
  out->set_reading_seq(r.seq);
  out->set_x_m(r.x_m);
  out->set_y_m(r.y_m);
  out->set_z_m(r.z_m);
  out->set_valid(r.valid);
  out->set_source_stamp_s(monotonic_s());
  if (device_->state() == devices::Lifecycle::kError) out->set_error(std::string(device_->error()));
}

// ---------------------------------------------------------------------------------------

std::string TrackerNode::open(const pb::Hello& hello) {
  try {
    const auto cfg = config_from_toml(hello.config_toml(), "the learner's config");
    tracker_ = std::make_unique<devices::SimTracker>(cfg.hardware.tracker);
  } catch (const core::InputError& e) {
    tracker_.reset();
    return std::string("tracker cannot start the run: ") + e.what();
  }
  // the embedded run's sensor stream, so that the networked run reproduces it
  rng_ = core::Rng(envs::sensor_seed(hello.run_seed()));
  stopped_ = false;
  return {};
}

std::string_view TrackerNode::state() const {
  if (stopped_) return "stopped";
  if (tracker_ == nullptr) return "idle";
  return devices::to_string(tracker_->state());
}

void TrackerNode::stop(std::string_view reason) {
  stopped_ = true;
  if (tracker_ != nullptr) tracker_->deactivate();
  log_.log(fmt::format("stop requested: {} -> tracker stopped", reason));
}

void TrackerNode::handle(const pb::Envelope& req, double /*now_s*/, pb::Envelope& reply) {
  if (tracker_ == nullptr) {
    set_refused(reply, "tracker: no run configured");
    return;
  }
  if (stopped_) {
    set_refused(reply, "tracker: stopped by request; open a new session");
    return;
  }
  if (req.has_trial_start()) {
    // a trial restarts simulated time, so the tracker restarts its schedule (as RealEnv::begin)
    tracker_->deactivate();
    tracker_->configure();
    tracker_->activate();
    set_ack(reply, state());
    return;
  }
  if (!req.has_tracker_input()) {
    set_refused(reply, "tracker: does not handle " + body_name(req));
    return;
  }
  const auto& in = req.tracker_input();
  auto* out = reply.mutable_tracker_frames();
  out->Clear();  // keeps the frames' storage for the next period
  const auto emit = [&](double now) {
    while (tracker_->poll(now, frame_)) {
      auto* f = out->add_frames();
      f->set_t_capture_s(frame_.t_s);
      f->set_frame_seq(frame_.seq);
      const auto put = [](pb::Marker* m, const devices::Marker& d) {
        m->set_x_m(d.x_m);
        m->set_y_m(d.y_m);
        m->set_z_m(d.z_m);
        m->set_visible(d.visible);
      };
      put(f->mutable_hand(), frame_.markers[devices::kHandMarker]);
      put(f->mutable_tip(), frame_.markers[devices::kTipMarker]);
    }
  };
  // the same order as the embedded environment: sample at each physics step, then deliver
  for (int i = 0; i < in.truth_t_s_size(); ++i) {
    const std::array<std::array<double, 3>, 2> truth{
        std::array<double, 3>{in.truth_hand_m(3 * i), in.truth_hand_m(3 * i + 1), in.truth_hand_m(3 * i + 2)},
        std::array<double, 3>{in.truth_tip_m(3 * i), in.truth_tip_m(3 * i + 1), in.truth_tip_m(3 * i + 2)}};
    tracker_->sample(in.truth_t_s(i), truth, rng_);
    if (tracker_->state() == devices::Lifecycle::kActive) emit(in.truth_t_s(i));
  }
  if (tracker_->state() == devices::Lifecycle::kActive) emit(in.t_s());
  out->set_period(in.period());
  out->set_t_s(in.t_s());
  out->set_overflow(tracker_->overflow_count());
  out->set_source_stamp_s(monotonic_s());
  if (tracker_->state() == devices::Lifecycle::kError) out->set_error(std::string(tracker_->error()));
}

// ---------------------------------------------------------------------------------------

std::string VirtualNode::open(const pb::Hello& hello) {
  try {
    const auto cfg = config_from_toml(hello.config_toml(), "the learner's config");
    space_ = std::make_unique<envs::VirtualSpace>(cfg.task, cfg.timing, cfg.hardware);
  } catch (const core::InputError& e) {
    space_.reset();
    return std::string("virtual space cannot start the run: ") + e.what();
  }
  stopped_ = false;
  in_trial_ = false;
  return {};
}

std::string_view VirtualNode::state() const {
  if (stopped_) return "stopped";
  if (space_ == nullptr) return "idle";
  return in_trial_ ? "running" : "ready";
}

void VirtualNode::stop(std::string_view reason) {
  stopped_ = true;
  in_trial_ = false;
  log_.log(fmt::format("stop requested: {} -> virtual space frozen", reason));
}

void VirtualNode::handle(const pb::Envelope& req, double /*now_s*/, pb::Envelope& reply) {
  if (space_ == nullptr) {
    set_refused(reply, "virtual: no run configured");
    return;
  }
  if (stopped_) {
    set_refused(reply, "virtual: stopped by request; open a new session");
    return;
  }
  if (req.has_trial_start()) {
    space_->begin(req.trial_start().theta0_rad());
    in_trial_ = true;
    set_ack(reply, state());
    return;
  }
  if (!req.has_virtual_input()) {
    set_refused(reply, "virtual: does not handle " + body_name(req));
    return;
  }
  const auto& in = req.virtual_input();
  const auto& r = in.reading();
  // the readings at the device's rate first, as the embedded environment feeds them
  for (int i = 0; i < r.stream_t_capture_s_size(); ++i) {
    space_->on_reading({r.stream_t_capture_s(i), r.stream_seq(i), r.stream_x_m(i), 0.0, 0.0, r.stream_valid(i)});
  }
  const devices::DeviceReading reading{r.t_capture_s(), r.reading_seq(), r.x_m(), r.y_m(), r.z_m(), r.valid()};
  envs::Observation obs;
  double x_measured = 0.0;
  const bool valid = space_->measure(in.t_s(), reading, obs, x_measured);
  auto* out = reply.mutable_virtual_state();
  out->set_period(in.period());
  out->set_t_s(in.t_s());
  out->set_valid(valid);
  if (valid) {
    out->set_x_m(obs.x_m);
    out->set_x_dot_m_s(obs.x_dot_m_s);
  }
  out->set_theta_rad(space_->pendulum().theta_rad);
  out->set_theta_dot_rad_s(space_->pendulum().theta_dot_rad_s);
}

// ---------------------------------------------------------------------------------------

ServeStats serve(Server& server, NodeLogic& node, EventLog& log, const ServeOptions& options) {
  ServeStats stats;
  Decoder decoder(server.max_bytes());
  // one reply envelope per request type, so that the oneof keeps its storage between requests
  std::array<pb::Envelope, 32> replies;
  std::uint64_t session = 0;
  std::uint64_t next_session = static_cast<std::uint64_t>(monotonic_s() * 1e3) << 16;
  std::uint64_t last_seq = 0;
  std::uint64_t seq = 0;
  std::string shown;
  const auto report = [&] {
    if (options.on_state && node.state() != shown) {
      shown = std::string(node.state());
      options.on_state(shown);
    }
  };
  report();
  while (options.quit == nullptr || !options.quit->load()) {
    node.tick(monotonic_s());
    report();
    if (!server.receive(options.poll_s)) continue;
    const double now = monotonic_s();
    const pb::Envelope* req = nullptr;
    const auto status = decoder.decode(server.data(), server.size(), req);
    pb::Envelope& out = replies[req != nullptr ? static_cast<std::size_t>(req->body_case()) % replies.size() : 0];
    // a reply speaks the version of its request (a Welcome: the version agreed), or the nearest
    // one this node speaks (a refused Hello from a newer peer)
    out.set_protocol(req != nullptr ? std::clamp(req->protocol(), kProtocolMinVersion, kProtocolVersion)
                                    : kProtocolVersion);
    out.set_seq(++seq);
    out.set_stamp_s(now);
    out.set_session(session);
    out.set_reply_to(req != nullptr ? req->seq() : 0);
    if (req == nullptr) {
      const auto n = decoder.rejects().total();
      if (n <= 10 || n % 1000 == 0) {
        log.log(fmt::format("rejected a {} message of {} bytes ({} rejected so far)", to_string(status),
                            server.size(), n));
      }
      if (status == DecodeStatus::kVersion) {
        set_refused(out, version_mismatch(decoder.last_protocol(), decoder.last_protocol()));
      } else {
        set_refused(out, fmt::format("rejected: {} message", to_string(status)));
      }
      server.reply(out);
      continue;
    }
    ++stats.requests;
    if (req->has_hello()) {
      const auto& h = req->hello();
      const std::uint32_t v = negotiate(h.protocol_min(), h.protocol_max(), node.min_protocol());
      std::string why;
      if (v == 0) {
        why = version_mismatch(h.protocol_min(), h.protocol_max(), node.min_protocol());
      } else if (h.expect() != pb::ROLE_UNSPECIFIED && h.expect() != node.role()) {
        why = fmt::format("this node is the {}, not the {}", role_name(node.role()), role_name(h.expect()));
      } else {
        why = node.open(h);
      }
      if (!why.empty()) {
        log.log(fmt::format("refused a session from '{}': {}", h.name(), why));
        set_refused(out, why);
        ++stats.refused;
      } else {
        session = ++next_session;
        last_seq = req->seq();
        out.set_protocol(v);
        auto* w = out.mutable_welcome();
        w->set_protocol(v);
        w->set_role(node.role());
        w->set_name(std::string(role_name(node.role())));
        w->set_session(session);
        w->set_server_time_s(now);
        node.limits(*w->mutable_limits());
        out.set_session(session);
        log.log(fmt::format("session {} opened by '{}' ({}, protocol {})", session, h.name(), role_name(h.role()), v));
      }
    } else if (req->has_stop()) {
      // a stop is obeyed from any client that got through authentication, session or not
      node.stop(req->stop().reason());
      set_ack(out, node.state());
    } else if (req->has_heartbeat()) {
      set_ack(out, node.state());
    } else if (session == 0 || req->session() != session) {
      set_refused(out, session == 0 ? std::string("no open session: send Hello first")
                                    : fmt::format("session {} is not open (the open one is {})", req->session(), session));
      ++stats.refused;
    } else if (req->seq() <= last_seq) {
      const auto why = fmt::format("{} message seq {} rejected (last was {})",
                                   req->seq() == last_seq ? "duplicated" : "out-of-order", req->seq(), last_seq);
      log.log(why);
      set_refused(out, why);
      ++stats.refused;
    } else {
      last_seq = req->seq();
      node.handle(*req, now, out);
      if (out.has_refused()) ++stats.refused;
    }
    // a request may imply a reply larger than a frame (many truth samples): refused, never sent
    if (const std::size_t n = out.ByteSizeLong(); n > server.max_bytes()) {
      const auto why = fmt::format("the {} reply would take {} bytes, more than the frame limit of {} bytes "
                                   "(net.max_message_bytes)", body_name(out), n, server.max_bytes());
      log.log(why);
      set_refused(out, why);
      ++stats.refused;
    }
    server.reply(out);
    report();
  }
  stats.rejects = decoder.rejects();
  stats.bad_frames = server.bad_frames();
  return stats;
}

}  // namespace vrl::net
