#include "vrl/net/remote_env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "vrl/core/check.h"
#include "vrl/core/units.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/envs/control_loop.h"
#include "vrl/tasks/pendulum.h"

namespace vrl::net {

RemoteEnv::RemoteEnv(const experiment::Config& c, const RemoteOptions& options)
    : c_(c),
      options_(options),
      steps_per_decision_(core::steps_per(c.timing.control_dt_s, c.timing.decision_dt_s)),
      plan_(c.task.planner.move_duration_s) {
  experiment::validate(c_);
  validate(c_.net);
  realtime_ = c_.net.clock == experiment::Clock::kRealtime;
  ctx_ = std::make_unique<zmq::context_t>(1);
  std::vector<std::pair<pb::Role, const std::string*>> nodes;
  if (c_.run.env == experiment::EnvKind::kVirtual) {
    nodes = {{pb::ROBOT, &options_.endpoints.robot}, {pb::DEVICE, &options_.endpoints.device},
             {pb::VIRTUAL, &options_.endpoints.virt}};
  } else if (c_.run.env == experiment::EnvKind::kReal) {
    nodes = {{pb::ROBOT, &options_.endpoints.robot}, {pb::TRACKER, &options_.endpoints.tracker}};
    real_.emplace(c_.hardware.pendulum_estimator);
  } else {
    throw core::InputError(fmt::format("the {} environment does not run across processes (virtual or real do)",
                                       experiment::to_string(c_.run.env)));
  }
  const SessionSettings settings = session_settings(c_, options_.name);
  const ClientOptions client = client_options(c_, options_.log, options_.stop);
  for (const auto& [role, ep] : nodes) {
    if (ep->empty()) throw core::InputError(fmt::format("no endpoint given for the {} node", role_name(role)));
    links_.push_back(std::make_unique<NodeSession>(*ctx_, role, *ep, options_.security, settings));
    NodeSession& l = *links_.back();
    if (role == pb::ROBOT) robot_ = std::make_unique<RemoteArm>(l, client);
    if (role == pb::DEVICE) device_ = std::make_unique<RemoteDevice>(l, client);
    if (role == pb::VIRTUAL) virt_ = &l;
    if (role == pb::TRACKER) tracker_ = std::make_unique<RemoteTracker>(l, client);
  }
  if (realtime_) timing_.reserve(static_cast<std::size_t>(3600.0 / c_.timing.control_dt_s));
}

RemoteEnv::~RemoteEnv() {
  stop_all("the learner finished");
}

std::vector<LinkStats> RemoteEnv::link_stats() const {
  std::vector<LinkStats> out;
  for (const auto& l : links_) out.push_back(l->stats());
  return out;
}

void RemoteEnv::stop_all(const std::string& reason) {
  // from the control thread itself (overruns), the loop stays; from outside it ends first
  if (loop_.joinable() && std::this_thread::get_id() != loop_.get_id()) stop_loop();
  for (auto& l : links_) l->stop(reason, std::min(0.2, c_.net.reply_timeout_s));
}

bool RemoteEnv::open_all(double wait_s) {
  const double deadline = monotonic_s() + wait_s;
  for (auto& l : links_) {
    if (l->up()) continue;
    // the others were told to stop when this one was lost: every session is reopened
    bool opened = false;
    try {
      opened = l->open(deadline, options_.stop);
    } catch (const core::InputError& e) {
      // before the run a refusal is the set-up's (a usage error); a node that comes back and
      // refuses the run it served is a fault of that node: the run ends as for a lost node
      if (!ever_open_) throw;
      fault_ = e.what();
      if (options_.log) options_.log->log(fault_);
      return false;
    }
    if (!opened) {
      fault_ = fmt::format("the {} node at {} did not answer within {} s", role_name(l->role()), l->endpoint(),
                           wait_s);
      if (options_.log) options_.log->log(fault_);
      return false;
    }
  }
  return true;
}

void RemoteEnv::lose(NodeSession& l, const std::string& why) {
  fault_ = why;
  if (options_.log) options_.log->log("link: " + why + "; stopping every node");
  l.mark_down();
  // the others go to their safe state; all sessions are reopened at the next trial
  stop_all(why);
  for (auto& other : links_) other->mark_down();
  pending_fault_ = true;
}

const pb::Envelope* RemoteEnv::exchange(NodeSession& l, pb::Envelope& req) {
  NodeSession::Outcome outcome;
  std::string why;
  const pb::Envelope* r = l.exchange(req, outcome, why);
  if (r != nullptr) return r;
  if (outcome == NodeSession::Outcome::kLost) {
    lose(l, why);
  } else {
    // a refusal means the node left its session (stopped, or replaced): open it again next trial
    fault_ = why;
    if (options_.log) options_.log->log(fault_);
    pending_fault_ = true;
  }
  return nullptr;
}

bool RemoteEnv::accept(LinkStatus s, RemoteClient& c) {
  switch (s) {
    case LinkStatus::kOk:
      return true;
    case LinkStatus::kLost:
      lose(c.session(), c.why());
      return false;
    case LinkStatus::kRefused:
      fault_ = c.why();
      if (options_.log) options_.log->log(fault_);
      pending_fault_ = true;
      return false;
    case LinkStatus::kFault:
      fault_ = c.why();
      if (options_.log && !c.event().empty()) options_.log->log(c.event());
      pending_fault_ = true;
      return false;
  }
  return false;
}

bool RemoteEnv::period(std::int64_t index, double t_start_s, double t_end_s, bool hold, double x_m, double xdot_m_s,
                       double& x_measured_m) {
  // robot: one set point, the hand after the period (and its truth, in simulation)
  const double age = realtime_ && !hold ? std::max(0.0, monotonic_s() - obs_stamp_s_) : 0.0;
  if (!hold && !obs_valid_) {
    // realtime: the control thread runs on after a period made the state invalid; no set point
    // follows from it (lockstep never gets here: the decision ended with that period)
    if (fault_.empty()) fault_ = "measurement became invalid (sensor stale or dropped out)";
    pending_fault_ = true;
    return false;
  }
  if (age > c_.net.max_data_age_s) {
    // the learner refuses first: no set point from stale data (the robot's own check of
    // data_age_s is the second line)
    fault_ = fmt::format("{}: {} {:.2f} s old at the set point of period {} (limit {} s, net.max_data_age_s); "
                         "no set point sent",
                         tracker_ != nullptr ? "tracker" : "device", tracker_ != nullptr ? "frames are" : "reading is",
                         age, index, c_.net.max_data_age_s);
    if (options_.log) options_.log->log("safety: " + fault_);
    pending_fault_ = true;
    return false;
  }
  if (!accept(robot_->set_point(index, t_start_s, x_m, xdot_m_s, hold, age), *robot_)) return false;
  // the robot's reply stays valid through the other links' exchanges (each client decodes its own)
  const auto& rs = robot_->reply();
  x_measured_m = 0.0;
  return tracker_ != nullptr ? measure_real(index, t_end_s, rs, x_measured_m)
                             : measure_virtual(index, t_end_s, rs, x_measured_m);
}

bool RemoteEnv::measure_virtual(std::int64_t index, double t_end_s, const pb::RobotState& rs, double& x_measured_m) {
  // device: the hand truth of the period, and its newest reading at the period's end, checked
  if (!accept(device_->exchange(index, t_end_s, &rs), *device_)) return false;
  // virtual space: the checked reading in, the state the learner sees out
  NodeSession& virt = *virt_;
  auto* vi = virt.work.mutable_virtual_input();
  vi->set_period(index);
  vi->set_t_s(t_end_s);
  *vi->mutable_reading() = device_->reading();
  const pb::Envelope* r = exchange(virt, virt.work);
  if (r == nullptr) return false;
  if (!r->has_virtual_state()) {
    lose(virt, "the virtual node answered with the wrong message");
    return false;
  }
  const auto& vs = r->virtual_state();
  obs_valid_ = vs.valid();
  if (obs_valid_) {
    obs_ = {vs.theta_rad(), vs.theta_dot_rad_s(), vs.x_m(), vs.x_dot_m_s()};
    x_measured_m = vs.x_m();
    // the state's age is that of the newest reading behind it: a refused one is not
    if (device_->stamp_ok()) obs_stamp_s_ = device_->stamp_local_s();
  }
  return true;
}

bool RemoteEnv::measure_real(std::int64_t index, double t_end_s, const pb::RobotState& rs, double& x_measured_m) {
  // tracker: the marker truth of the period (simulation), the frames delivered by its end, checked
  if (!accept(tracker_->exchange(index, t_end_s, &rs), *tracker_)) return false;
  for (const auto& f : tracker_->frames()) real_->on_frame(f);
  // the estimator runs here, as in envs::RealEnv, so the numbers are the embedded run's
  obs_valid_ = real_->measure(t_end_s, obs_, x_measured_m);
  if (obs_valid_ && tracker_->stamp_ok()) obs_stamp_s_ = tracker_->stamp_local_s();
  return true;
}

envs::Observation RemoteEnv::reset(core::Rng& rng) {
  const double theta0 = core::deg_to_rad(c_.task.theta0_std_deg) * rng.normal();
  // the control thread ends with the trial; the links are this thread's again
  stop_loop();
  ++trial_;
  if (gave_up_) {
    // the lost node's message stays the fault of every later trial
    pending_fault_ = true;
    return obs_;
  }
  pending_fault_ = false;
  fault_.clear();
  const bool all_up = std::all_of(links_.begin(), links_.end(), [](const auto& l) { return l->up(); });
  if (!all_up && !open_all(c_.net.resume_timeout_s)) {
    // a lost node that does not return ends the run: every later trial is void at once
    if (ever_open_ || !stop_requested()) gave_up_ = true;
    pending_fault_ = true;
    return obs_;
  }
  if (!all_up && ever_open_ && options_.log) options_.log->log(fmt::format("every node is back; resuming at trial {}", trial_));
  ever_open_ = true;
  for (auto& l : links_) {
    auto* ts = l->trial.mutable_trial_start();
    ts->set_trial(trial_);
    ts->set_theta0_rad(theta0);
    ts->set_home_x_m(0.0);
    if (exchange(*l, l->trial) == nullptr) return obs_;
  }
  if (real_) real_->begin();
  // the sensors restart their counters at every TrialStart
  if (tracker_) tracker_->begin_trial();
  if (device_) device_->begin_trial();
  plan_.reset();
  period_ = 0;
  // the sensors run on the held pose before release, so the first estimate is valid
  const double dt = c_.timing.control_dt_s;
  if (realtime_) clock_.start(monotonic_s(), dt);
  const bool warmed = envs::run_warmup(c_.hardware.warmup_s, dt, [&](std::int64_t index, double t0, double t1) {
    if (realtime_) clock_.wait_next();
    double x_meas = 0.0;
    return period(index, t0, t1, true, 0.0, 0.0, x_meas);
  });
  if (!warmed) return obs_;
  t_s_ = 0.0;
  if (!obs_valid_) {
    // what the sensor sent and what became of it
    std::string why;
    const RemoteClient* sensor = device_ != nullptr ? static_cast<const RemoteClient*>(device_.get()) : tracker_.get();
    const std::string& refused = sensor->last_refusal();
    if (device_ != nullptr && c_.hardware.hand_accel == envs::HandAccel::kFit && device_->stream_accepted() == 0) {
      why = device_->stream_received() == 0
                ? fmt::format("the device at {} sent no readings in DeviceReading.stream_* during the {} s warm-up "
                              "of trial {}",
                              device_->session().endpoint(), c_.hardware.warmup_s, trial_)
                : fmt::format("the device at {} sent {} readings in DeviceReading.stream_* during the {} s warm-up "
                              "of trial {}, and none could be taken{}{}",
                              device_->session().endpoint(), device_->stream_received(), c_.hardware.warmup_s,
                              trial_, refused.empty() ? " (all invalid)" : "; the last was refused: ", refused);
      why += "; hardware.hand_accel = \"fit\" needs them (the device's readings of each period, "
             "docs/protocol.md section 5), or set hardware.hand_accel = \"difference\"";
    } else {
      why = fmt::format("no valid measurement after the {} s warm-up of trial {}{}{}; raise hardware.warmup_s or the "
                        "sensor rate",
                        c_.hardware.warmup_s, trial_,
                        refused.empty() ? "" : fmt::format(" (the {}'s last refused: ", device_ != nullptr ? "device" : "tracker"),
                        refused.empty() ? "" : refused + ")");
    }
    why = fmt::format("{} environment: {}", name(), why);
    // before any trial warmed up this is the set-up's fault (a usage error); once the run is
    // under way it is the hardware's: the trial is void, and ten in a row end the run
    if (!ever_warmed_) throw core::InputError(why);
    fault_ = std::move(why);
    if (options_.log) options_.log->log("fault: " + fault_);
    pending_fault_ = true;
    return obs_;
  }
  ever_warmed_ = true;
  last_obs_ = obs_;
  last_valid_ = true;
  if (realtime_) start_loop();
  return obs_;
}

bool RemoteEnv::control_period(double late_s, PeriodOut& out) {
  // the same set point as the embedded environment's
  const double dt = c_.timing.control_dt_s;
  const auto target = envs::period_target(plan_, dt);
  const double t_sent = monotonic_s();
  const double stamp_before = obs_stamp_s_;
  double x_meas = 0.0;
  const bool ok = period(++period_, t_s_, t_s_ + dt, false, target.x_m, target.xdot_m_s, x_meas);
  plan_.advance(dt);
  t_s_ += dt;
  out = {ok, obs_valid_, obs_, t_s_, target.x_m, x_meas};
  if (!realtime_) return ok;
  // realtime: the period's timing, and the overrun rule
  const double t_done = monotonic_s();
  PeriodTiming pt;
  pt.trial = trial_;
  pt.period = period_;
  pt.wake_late_s = late_s;
  pt.cycle_s = t_done - t_sent;
  pt.latency_s = t_sent - stamp_before;
  pt.overrun = t_done > clock_.deadline_s() + dt;
  timing_.add(pt);
  overruns_in_a_row_ = pt.overrun ? overruns_in_a_row_ + 1 : 0;
  if (pt.overrun && options_.log) {
    options_.log->log(fmt::format("overrun: period {} of trial {} ended {:.3f} ms after its deadline", period_, trial_,
                                  (t_done - clock_.deadline_s() - dt) * 1e3));
  }
  if (overruns_in_a_row_ >= c_.net.max_overruns) {
    fault_ = fmt::format("{} overruns in a row: stopping the robot", overruns_in_a_row_);
    if (options_.log) options_.log->log("safety: " + fault_);
    stop_all(fault_);
    overruns_in_a_row_ = 0;
    pending_fault_ = true;
    out.ok = false;
  }
  return out.ok;
}

void RemoteEnv::start_loop() {
  VRL_CHECK(!loop_.joinable());
  {
    std::lock_guard<std::mutex> lock(mu_);
    quit_loop_ = false;
    has_u_ = false;
    head_ = tail_ = 0;
  }
  loop_ = std::thread([this] {
    // one set point per period on absolute deadlines; the learner only posts decisions, so a
    // slow learning update delays a decision (counted), never a set point
    std::int64_t k = 0;
    bool broken = false;
    for (;;) {
      const double late = clock_.wait_next();
      double u = 0.0;
      bool fresh = false;
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (quit_loop_) return;
        if (k % steps_per_decision_ == 0) {
          fresh = has_u_;
          u = u_;
          has_u_ = false;
        }
      }
      if (k % steps_per_decision_ == 0) {
        if (fresh) {
          plan_.decide(u);
        } else if (k > 0 || trial_ > 0) {
          ++late_decisions_;
          if (options_.log && late_decisions_ <= 10) {
            options_.log->log(fmt::format("late decision at period {} of trial {}: the move continues", period_ + 1, trial_));
          }
        }
      }
      ++k;
      PeriodOut out;
      if (broken || stop_requested()) {
        // after a fault no set point is sent; the robot's watchdog holds the arm
        out.ok = false;
      } else if (!control_period(late, out)) {
        broken = true;
      }
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (head_ - tail_ < results_.size()) results_[head_++ % results_.size()] = out;
      }
      cv_.notify_all();
    }
  });
}

void RemoteEnv::stop_loop() {
  if (!loop_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    quit_loop_ = true;
  }
  loop_.join();
}

envs::StepResult RemoteEnv::step(double u_m, core::Rng& /*rng*/) {
  envs::StepResult r;
  // never command the arm from an invalid measurement, a non-finite action or a broken link
  const char* refused = envs::refuse_decision(realtime_ ? last_valid_ : obs_valid_, u_m);
  if (pending_fault_ || refused != nullptr || stop_requested()) {
    if (stop_requested()) {
      stop_all("stopped by request");
      fault_ = "stopped by request";
    } else if (!pending_fault_) {
      fault_ = refused;
    }
    r.status = envs::StepStatus::kFault;
    r.obs = realtime_ ? last_obs_ : obs_;
    return r;
  }
  if (!realtime_) {
    plan_.decide(u_m);
  } else {
    std::lock_guard<std::mutex> lock(mu_);
    u_ = u_m;
    has_u_ = true;
  }
  // the embedded environments' loop, over the links; in realtime each period is the control
  // thread's
  const auto period = [&] {
    PeriodOut out;
    if (!realtime_) {
      control_period(0.0, out);
    } else {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return head_ > tail_; });
      out = results_[tail_++ % results_.size()];
    }
    if (!out.ok && fault_.empty()) fault_ = "stopped by request";
    return out;
  };
  r = envs::run_decision(steps_per_decision_, period, observer_, c_.task.failure, fault_);
  if (!realtime_) {
    r.obs = obs_;
  } else if (r.control_steps == 0) {
    r.obs = last_obs_;
  }
  last_obs_ = r.obs;
  last_valid_ = r.status != envs::StepStatus::kFault;
  return r;
}

}  // namespace vrl::net
