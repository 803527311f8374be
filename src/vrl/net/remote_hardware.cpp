#include "vrl/net/remote_hardware.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "vrl/net/protocol.h"

namespace vrl::net {

SessionSettings session_settings(const experiment::Config& c, std::string_view name) {
  SessionSettings s;
  s.name = std::string(name);
  s.clock = c.net.clock == experiment::Clock::kRealtime ? pb::REALTIME : pb::LOCKSTEP;
  s.run_seed = static_cast<std::uint64_t>(c.run.seed);
  s.config_toml = experiment::to_toml(c);
  s.reply_timeout_s = c.net.reply_timeout_s;
  s.max_message_bytes = c.net.max_message_bytes;
  return s;
}

ClientOptions client_options(const experiment::Config& c, EventLog* log,
                             const std::atomic<bool>* stop) {
  ClientOptions o;
  o.resume_timeout_s = c.net.resume_timeout_s;
  o.max_data_age_s = c.net.max_data_age_s;
  o.log = log;
  o.stop = stop;
  return o;
}

// ---- RemoteClient ----

LinkStatus RemoteClient::exchange(pb::Envelope& req, const pb::Envelope*& reply) {
  NodeSession::Outcome outcome;
  reply = session_.exchange(req, outcome, why_);
  if (reply != nullptr) return LinkStatus::kOk;
  return outcome == NodeSession::Outcome::kRefused ? LinkStatus::kRefused : LinkStatus::kLost;
}

bool RemoteClient::configure_session(core::LifecycleState& life) {
  if (!life.configure()) return false;
  if (session_.up()) return true;
  if (!session_.open(monotonic_s() + options_.resume_timeout_s, options_.stop)) {
    life.fault(fmt::format("the {} node at {} did not answer within {} s",
                           role_name(session_.role()), session_.endpoint(),
                           options_.resume_timeout_s));
    return false;
  }
  return true;
}

bool RemoteClient::start_trial_session(core::LifecycleState& life, std::int64_t trial,
                                       double theta0_rad, double home_x_m) {
  if (life.state() != core::Lifecycle::kInactive) {
    life.activate();  // a no-op when active, a fault when unconfigured
    return false;
  }
  if (!session_.up()) {
    life.fault(fmt::format("the {} node at {} has no open session (configure first)",
                           role_name(session_.role()), session_.endpoint()));
    return false;
  }
  if (start_trial(trial, theta0_rad, home_x_m) != LinkStatus::kOk) {
    life.fault(why_);
    return false;
  }
  return life.activate();
}

LinkStatus RemoteClient::start_trial(std::int64_t trial, double theta0_rad, double home_x_m) {
  auto* ts = session_.trial.mutable_trial_start();
  ts->set_trial(trial);
  ts->set_theta0_rad(theta0_rad);
  ts->set_home_x_m(home_x_m);
  const pb::Envelope* r = nullptr;
  return exchange(session_.trial, r);
}

void RemoteClient::estop_session(core::LifecycleState& life, std::string_view reason) {
  // the node goes to its safe state first; the piece latches whether or not it answered
  session_.stop(reason, 0.2);
  life.estop(reason);
}

void RemoteClient::reject(std::uint64_t& counter, std::string_view what, const std::string& why) {
  last_refusal_.assign(why);  // for the warm-up's message, when nothing was taken
  const auto k = ++counter;
  if (options_.log != nullptr && (k <= 10 || k % 1000 == 0)) {
    options_.log->log(fmt::format("rejected a {} ({} so far): {}", what, k, why));
  }
}

bool RemoteClient::stamp_believed(double source_stamp_s, double& local_s) const {
  local_s = session_.local(source_stamp_s);
  const double now = monotonic_s();
  return local_s <= now + session_.slack_s(now, options_.max_data_age_s);
}

bool RemoteClient::too_old(double local_s, std::string_view what) {
  const double age = session_.last_sent_s() - local_s;
  if (!(age > options_.max_data_age_s)) return false;
  // stale data voids the period before any set point is computed from it; the robot's own check
  // of SetPoint.data_age_s is the second line
  why_ = fmt::format("{}: {} {:.2f} s old when asked for (source_stamp_s; limit {} s, net.max_data_age_s)",
                     role_name(session_.role()), what, age, options_.max_data_age_s);
  event_ = "fault: " + why_;
  return true;
}

// ---- RemoteArm ----

void RemoteArm::configure() {
  if (configure_session(life_)) have_seq_ = false;
  reply_ = nullptr;
}

void RemoteArm::activate(double home_x_m) {
  reply_ = nullptr;  // the node's last reply is of the last trial
  if (start_trial_session(life_, ++trials_, theta0_rad_, home_x_m)) have_seq_ = false;
}

void RemoteArm::estop(std::string_view reason) {
  reply_ = nullptr;
  estop_session(life_, reason);
}

LinkStatus RemoteArm::set_point(std::int64_t period, double t_s, double x_m, double xdot_m_s,
                                bool hold, double data_age_s) {
  reply_ = nullptr;
  auto* sp = session_.work.mutable_set_point();
  sp->set_period(period);
  sp->set_t_s(t_s);
  sp->set_x_m(x_m);
  sp->set_xdot_m_s(xdot_m_s);
  sp->set_hold(hold);
  sp->set_data_age_s(data_age_s);
  const pb::Envelope* r = nullptr;
  if (const auto s = exchange(session_.work, r); s != LinkStatus::kOk) return s;
  if (!r->has_robot_state()) {
    why_ = "the robot node answered a set point with the wrong message";
    return LinkStatus::kLost;
  }
  const auto& rs = r->robot_state();
  if (!rs.event().empty() || rs.state() != pb::ARM_ACTIVE) {
    why_ = "robot: " + (rs.event().empty() ? std::string("the arm is not active") : rs.event());
    event_ = "safety: " + why_;
    return LinkStatus::kFault;
  }
  reply_ = &rs;
  return LinkStatus::kOk;
}

void RemoteArm::command(const robot::SetPoint& sp) {
  if (!life_.active()) {
    life_.fault("set point while the arm is not active");
    return;
  }
  if (const char* why = robot::refuse_set_point(sp, have_seq_, last_seq_)) {
    life_.fault(why);
    return;
  }
  have_seq_ = true;
  last_seq_ = sp.seq;
  const auto& h = sp.target;
  if (set_point(static_cast<std::int64_t>(sp.seq), sp.t_s, h.x_m, h.xdot_m_s, false, 0.0) !=
      LinkStatus::kOk) {
    life_.fault(why_);
  }
}

void RemoteArm::hold(std::int64_t period, double t_start_s) {
  if (!life_.active()) {
    life_.fault("warm-up period while the arm is not active");
    return;
  }
  if (set_point(period, t_start_s, 0.0, 0.0, true, 0.0) != LinkStatus::kOk) life_.fault(why_);
}

robot::HandMeasurement RemoteArm::measure() const {
  if (!life_.active() || reply_ == nullptr) return {};
  return {reply_->t_s(), {reply_->hand_x_m(), reply_->hand_xdot_m_s(), 0.0}, true};
}

// ---- RemoteDevice ----

RemoteDevice::RemoteDevice(NodeSession& session, const ClientOptions& options)
    : RemoteClient(session, options) {
  stream_truth_t_s_.reserve(1024);
}

void RemoteDevice::configure() {
  if (configure_session(life_)) begin_trial();
}

void RemoteDevice::activate() {
  // a trial restarts simulated time, so the node restarts its schedule and counter
  if (start_trial_session(life_, ++trials_, 0.0, 0.0)) begin_trial();
}

void RemoteDevice::estop(std::string_view reason) { estop_session(life_, reason); }

void RemoteDevice::begin_trial() {
  last_stream_seq_ = last_reading_seq_ = 0;
  last_stream_t_s_ = last_reading_t_s_ = 0.0;
  stream_entries_ = stream_received_ = stream_accepted_ = 0;
  last_refusal_.clear();
  have_period_ = false;
  checked_.Clear();
  stream_truth_t_s_.clear();
}

LinkStatus RemoteDevice::exchange(std::int64_t period, double t_end_s,
                                  const pb::RobotState* truth) {
  have_period_ = false;
  // device: the hand truth of the period, and its newest reading at the period's end
  auto* di = session_.work.mutable_device_input();
  di->set_period(period);
  di->set_t_s(t_end_s);
  if (truth != nullptr) {
    *di->mutable_truth_t_s() = truth->truth_t_s();
    *di->mutable_truth_x_m() = truth->truth_x_m();
    *di->mutable_truth_z_m() = truth->truth_z_m();
  } else {
    di->clear_truth_t_s();
    di->clear_truth_x_m();
    di->clear_truth_z_m();
  }
  const pb::Envelope* r = nullptr;
  if (const auto s = RemoteClient::exchange(session_.work, r); s != LinkStatus::kOk) return s;
  if (!r->has_device_reading()) {
    why_ = "the device node answered with the wrong message";
    return LinkStatus::kLost;
  }
  const auto& dr = r->device_reading();
  if (!dr.error().empty()) {
    why_ = "device: " + dr.error();
    event_ = "fault: the device reports an error: " + dr.error();
    return LinkStatus::kFault;
  }
  // a reading that fails its checks is forwarded as no reading (as a dropout), counted and logged
  checked_ = dr;
  stamp_ok_ = stamp_believed(dr.source_stamp_s(), stamp_local_s_);
  stream_received_ += static_cast<std::uint64_t>(dr.stream_t_capture_s_size());
  bool carries_reading = dr.valid();
  for (int i = 0; i < dr.stream_valid_size() && !carries_reading; ++i) carries_reading = dr.stream_valid(i);
  if (stamp_ok_ && carries_reading && too_old(stamp_local_s_, "reading is")) {
    last_refusal_.assign(why_);
    have_period_ = false;
    return LinkStatus::kFault;
  }
  auto& rejected = session_.counters().rejected_readings;
  if (!stamp_ok_) {
    reject(
        rejected, "device reading",
        fmt::format(
            "the device's reading of period {} is stamped {:.3f} s in the future (source_stamp_s)",
            period, stamp_local_s_ - monotonic_s()));
    checked_.set_valid(false);
    for (int i = 0; i < checked_.stream_valid_size(); ++i) checked_.set_stream_valid(i, false);
  } else {
    stream_entries_ += static_cast<std::uint64_t>(dr.stream_t_capture_s_size());
    for (int i = 0; i < dr.stream_t_capture_s_size(); ++i) {
      const auto why = check_reading(dr.stream_valid(i), dr.stream_seq(i), dr.stream_t_capture_s(i),
                                     last_stream_seq_, last_stream_t_s_, t_end_s);
      if (!why.empty()) {
        reject(rejected, "device reading", "stream_*: " + why);
        checked_.set_stream_valid(i, false);
      } else if (dr.stream_valid(i)) {
        last_stream_seq_ = dr.stream_seq(i);
        last_stream_t_s_ = dr.stream_t_capture_s(i);
        ++stream_accepted_;
      }
    }
    const auto why = check_reading(dr.valid(), dr.reading_seq(), dr.t_capture_s(),
                                   last_reading_seq_, last_reading_t_s_, t_end_s);
    if (!why.empty()) {
      reject(rejected, "device reading", why);
      checked_.set_valid(false);
    } else if (dr.valid()) {
      last_reading_seq_ = dr.reading_seq();
      last_reading_t_s_ = dr.t_capture_s();
    }
  }
  // the stream's entries belong to the truth times they were asked at (none without truth)
  stream_truth_t_s_.clear();
  if (truth != nullptr && truth->truth_t_s_size() == checked_.stream_t_capture_s_size()) {
    stream_truth_t_s_.assign(truth->truth_t_s().begin(), truth->truth_t_s().end());
  }
  t_end_s_ = t_end_s;
  have_period_ = true;
  return LinkStatus::kOk;
}

void RemoteDevice::run_period(std::int64_t period, double t_end_s, const pb::RobotState* truth) {
  if (!life_.active()) return;
  if (exchange(period, t_end_s, truth) != LinkStatus::kOk) life_.fault(why_);
}

devices::DeviceReading RemoteDevice::latest(double now_s) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  devices::DeviceReading none{0.0, 0, kNaN, kNaN, kNaN, false};
  if (!life_.active()) {
    life_.fault("reading while the device is not active");
    return none;
  }
  if (!have_period_) return none;
  if (now_s >= t_end_s_ || stream_truth_t_s_.empty()) {
    if (!checked_.valid()) return none;
    return {checked_.t_capture_s(), checked_.reading_seq(), checked_.x_m(),
            checked_.y_m(),         checked_.z_m(),         true};
  }
  // the stream entry of the newest physics step at or before now
  const auto it = std::upper_bound(stream_truth_t_s_.begin(), stream_truth_t_s_.end(), now_s);
  if (it == stream_truth_t_s_.begin()) return none;
  const int i = static_cast<int>(it - stream_truth_t_s_.begin()) - 1;
  if (!checked_.stream_valid(i)) return none;
  return {checked_.stream_t_capture_s(i),
          checked_.stream_seq(i),
          checked_.stream_x_m(i),
          0.0,
          0.0,
          true};
}

void RemoteDevice::send_force(double fx_N, double fy_N, double fz_N) {
  if (!life_.active()) {
    life_.fault("force command while the device is not active");
    return;
  }
  if (!std::isfinite(fx_N) || !std::isfinite(fy_N) || !std::isfinite(fz_N))
    life_.fault("force command is not finite");
}

// ---- RemoteTracker ----

RemoteTracker::RemoteTracker(NodeSession& session, const ClientOptions& options)
    : RemoteClient(session, options) {
  frames_.reserve(1024);
}

void RemoteTracker::configure() {
  if (configure_session(life_)) begin_trial();
}

void RemoteTracker::activate() {
  if (start_trial_session(life_, ++trials_, 0.0, 0.0)) begin_trial();
}

void RemoteTracker::estop(std::string_view reason) { estop_session(life_, reason); }

void RemoteTracker::begin_trial() {
  last_refusal_.clear();
  last_frame_seq_ = 0;
  last_frame_t_s_ = 0.0;
  frames_.clear();
  next_ = 0;
}

LinkStatus RemoteTracker::exchange(std::int64_t period, double t_end_s,
                                   const pb::RobotState* truth) {
  frames_.clear();
  next_ = 0;
  // tracker: the marker truth of the period (simulation), the frames delivered by its end
  auto* ti = session_.work.mutable_tracker_input();
  ti->set_period(period);
  ti->set_t_s(t_end_s);
  const int n = truth != nullptr ? truth->truth_t_s_size() : 0;
  if (truth != nullptr && truth->truth_hand_marker_m_size() == 3 * n &&
      truth->truth_tip_marker_m_size() == 3 * n) {
    *ti->mutable_truth_t_s() = truth->truth_t_s();
    *ti->mutable_truth_hand_m() = truth->truth_hand_marker_m();
    *ti->mutable_truth_tip_m() = truth->truth_tip_marker_m();
  } else {
    // a real robot sends no marker truth; a real tracker needs none
    ti->clear_truth_t_s();
    ti->clear_truth_hand_m();
    ti->clear_truth_tip_m();
  }
  // frames are handed out at the period's last physics step (its end, without truth)
  release_s_ = n > 0 ? std::min(t_end_s, truth->truth_t_s(n - 1)) : t_end_s;
  const pb::Envelope* r = nullptr;
  if (const auto s = RemoteClient::exchange(session_.work, r); s != LinkStatus::kOk) return s;
  if (!r->has_tracker_frames()) {
    why_ = "the tracker node answered with the wrong message";
    return LinkStatus::kLost;
  }
  const auto& tf = r->tracker_frames();
  if (!tf.error().empty()) {
    why_ = "tracker: " + tf.error();
    event_ = "fault: the tracker reports an error: " + tf.error();
    return LinkStatus::kFault;
  }
  auto& rejected = session_.counters().rejected_frames;
  stamp_ok_ = stamp_believed(tf.source_stamp_s(), stamp_local_s_);
  if (!stamp_ok_) {
    // a message from the future: none of its frames is believed
    reject(rejected, "tracker frame",
           fmt::format("the tracker's frames of period {} are stamped {:.3f} s in the future "
                       "(source_stamp_s); "
                       "{} dropped",
                       period, stamp_local_s_ - monotonic_s(), tf.frames_size()));
    return LinkStatus::kOk;
  }
  if (tf.frames_size() > 0 && too_old(stamp_local_s_, "frames are")) {
    last_refusal_.assign(why_);
    return LinkStatus::kFault;
  }
  for (const auto& f : tf.frames()) {
    // a frame the estimator cannot take (out of order, from the future, NaN while visible) is
    // dropped and counted; the estimator then sees a missing frame, as on a dropout
    const std::string why = check_frame(f, last_frame_seq_, last_frame_t_s_, t_end_s);
    if (!why.empty()) {
      reject(rejected, "tracker frame", why);
      continue;
    }
    last_frame_seq_ = f.frame_seq();
    last_frame_t_s_ = f.t_capture_s();
    devices::TrackerFrame frame;
    frame.t_s = f.t_capture_s();
    frame.seq = f.frame_seq();
    const auto get = [](const pb::Marker& m, devices::Marker& d) {
      d = {m.x_m(), m.y_m(), m.z_m(), m.visible()};
    };
    get(f.hand(), frame.markers[devices::kHandMarker]);
    get(f.tip(), frame.markers[devices::kTipMarker]);
    frames_.push_back(frame);
  }
  return LinkStatus::kOk;
}

void RemoteTracker::run_period(std::int64_t period, double t_end_s, const pb::RobotState* truth) {
  if (!life_.active()) return;
  if (exchange(period, t_end_s, truth) != LinkStatus::kOk) life_.fault(why_);
}

bool RemoteTracker::poll(double now_s, devices::TrackerFrame& out) {
  if (!life_.active()) {
    life_.fault("poll while the tracker is not active");
    return false;
  }
  if (next_ >= frames_.size() || now_s < release_s_) return false;
  out = frames_[next_++];
  return true;
}

// ---- NodePlant ----

void NodePlant::begin_period(std::int64_t index, double t_start_s, double t_end_s, bool hold) {
  // the warm-up holds the hand; otherwise the set point just sent moved the robot node's world
  if (hold) arm_.hold(index, t_start_s);
  if (arm_.state() != core::Lifecycle::kActive || !arm_.has_reply()) return;
  const pb::RobotState* truth = &arm_.reply();
  if (device_ != nullptr) device_->run_period(index, t_end_s, truth);
  if (tracker_ != nullptr) tracker_->run_period(index, t_end_s, truth);
}

}  // namespace vrl::net
