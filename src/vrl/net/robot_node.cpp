#include "vrl/net/robot_node.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "vrl/core/check.h"
#include "vrl/core/units.h"
#include "vrl/envs/arm_envs.h"
#include "vrl/net/replies.h"

namespace vrl::net {
namespace {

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

}  // namespace

RobotNode::RobotNode(const experiment::NetParams& local, EventLog& log, std::string own_model_path)
    : local_(local), log_(log), own_model_path_(std::move(own_model_path)) {
  validate(local_);
}

RobotNode::~RobotNode() = default;

pb::ArmState RobotNode::arm_state() const { return sim_ != nullptr ? net::arm_state(sim_->state()) : idle_state_; }

std::string RobotNode::open(const pb::Hello& hello) {
  idle_state_ = arm_state();
  sim_.reset();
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
  with_pole_ = cfg_.run.env == experiment::EnvKind::kReal;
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
    sim_ = std::make_unique<robot::SimArm>(envs::arm_params(cfg_.hardware, cfg_.timing, with_pole_));
  } catch (const core::InputError& e) {
    sim_.reset();
    return std::string("robot cannot start the run: ") + e.what();
  }
  // the workspace is the robot's own limit, narrowed to what the arm can reach
  experiment::NetParams eff = local_;
  eff.x_min_m = std::max(eff.x_min_m, sim_->world().hand_x_min_m());
  eff.x_max_m = std::min(eff.x_max_m, sim_->world().hand_x_max_m());
  guard_ = std::make_unique<SetPointGuard>(eff, cfg_.timing.control_dt_s);
  local_ = eff;
  lockstep_ = hello.clock() != pb::REALTIME;
  idle_state_ = pb::ARM_INACTIVE;
  return {};
}

void RobotNode::limits(pb::SafetyLimits& out) const {
  out.set_x_min_m(local_.x_min_m);
  out.set_x_max_m(local_.x_max_m);
  out.set_v_max_m_s(local_.v_max_m_s);
  out.set_a_max_m_s2(local_.a_max_m_s2);
  out.set_watchdog_s(local_.watchdog_s);
}

std::string_view RobotNode::state() const { return arm_state_name(arm_state()); }

void RobotNode::controlled_stop(bool estop, std::string_view cause) {
  // the arm holds the hand where it is; an e-stop stays one until a new session (the lifecycle
  // keeps it through a later fault)
  if (sim_ != nullptr) {
    if (estop) {
      sim_->estop(cause);
    } else {
      sim_->fault(cause);
    }
  } else if (estop) {
    idle_state_ = pb::ARM_ESTOPPED;
  } else if (idle_state_ != pb::ARM_ESTOPPED) {
    idle_state_ = pb::ARM_STOPPED;
  }
  event_ = bounded(cause);
  log_.log(fmt::format("safety: {} -> arm {}", cause, state()));
}

void RobotNode::stop(std::string_view reason) {
  controlled_stop(true, fmt::format("stop requested: {}", bounded(reason)));
}

void RobotNode::tick(double now_s) {
  if (arm_state() == pb::ARM_ACTIVE && now_s - last_command_s_ > local_.watchdog_s) {
    controlled_stop(false, fmt::format("watchdog: no set point for {:.3f} s (limit {} s)",
                                                 now_s - last_command_s_, local_.watchdog_s));
  }
}

namespace {
// the largest starting angle a TrialStart may ask for: the pole above the horizontal
constexpr double kMaxTheta0_rad = 1.5707963267948966;
// how far the hand may pass the workspace's edge before the arm is stopped: a servo's overshoot
constexpr double kHandOvershoot_m = 0.01;
}  // namespace

void RobotNode::handle(const pb::Envelope& req, double now_s, pb::Envelope& reply) {
  if (sim_ == nullptr) {
    set_refused(reply, "robot: no run configured");
    return;
  }
  robot::Arm& arm = *sim_;
  if (req.has_trial_start()) {
    if (arm.state() == core::Lifecycle::kEstopped) {
      set_refused(reply, "robot: stopped by request (" + event_ + "); open a new session to move again");
      return;
    }
    const auto& ts = req.trial_start();
    // a message is input: a pole starts near upright, a hand at a finite home (issue 22 item 9)
    if (!std::isfinite(ts.theta0_rad()) || std::abs(ts.theta0_rad()) > kMaxTheta0_rad ||
        !(ts.home_x_m() >= local_.x_min_m && ts.home_x_m() <= local_.x_max_m)) {
      set_refused(reply, fmt::format("robot: cannot start the trial: TrialStart.theta0_rad = {} and home_x_m = {} "
                                     "(a pole's starting angle is within ±{:.4f} rad, a home inside the workspace "
                                     "[{}, {}] m)",
                                     ts.theta0_rad(), ts.home_x_m(), kMaxTheta0_rad, local_.x_min_m, local_.x_max_m));
      return;
    }
    sim_->set_pole_angle(ts.theta0_rad());
    arm.deactivate();
    arm.configure();
    arm.activate(ts.home_x_m());
    if (arm.state() != core::Lifecycle::kActive) {
      set_refused(reply, std::string("robot: cannot start the trial: ") + std::string(arm.error()));
      return;
    }
    guard_->reset(ts.home_x_m());
    home_x_m_ = ts.home_x_m();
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
  if (arm.state() != core::Lifecycle::kActive) {
    // no motion while stopped: report why, once per command
    out->set_event("refused: the arm is " + std::string(state()) + (event_.empty() ? "" : " (" + event_ + ")"));
  } else {
    const std::string cause = guard_->check(sp, lockstep_, now_s - req.stamp_s());
    if (!cause.empty()) {
      if (guard_->must_stop()) {
        controlled_stop(false, cause);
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
      if (!sp.hold()) {
        arm.command({sp.t_s(), static_cast<std::uint64_t>(sp.period()), {sp.x_m(), sp.xdot_m_s(), 0.0}});
        if (arm.state() != core::Lifecycle::kActive) {
          event_ = bounded(arm.error());
          log_.log(fmt::format("safety: the arm refused the set point: {} -> arm {}", event_, state()));
          out->set_event(event_);
        }
      }
      const physics::ArmWorld& truth = sim_->world();
      for (int k = 1; k <= n; ++k) {
        if (!sp.hold()) sim_->step_physics();
        out->add_truth_t_s(sp.t_s() + k * h);
        out->add_truth_x_m(truth.hand_x_m());
        out->add_truth_z_m(truth.hand_z_m());
        if (with_pole_) {
          for (double v : truth.marker_position(physics::Marker::kHand)) out->add_truth_hand_marker_m(v);
          for (double v : truth.marker_position(physics::Marker::kPoleTip)) out->add_truth_tip_marker_m(v);
        }
      }
      // the set point was inside the workspace; the hand itself must be too, whatever the servo
      // did on the way, give or take a servo's overshoot at the edge (issue 22 item 9)
      if (arm.state() == core::Lifecycle::kActive && !(truth.hand_x_m() >= local_.x_min_m - kHandOvershoot_m &&
                                                       truth.hand_x_m() <= local_.x_max_m + kHandOvershoot_m)) {
        controlled_stop(false, fmt::format("the hand at x = {:.4f} m left the workspace [{}, {}] m by more than {} m",
                                           truth.hand_x_m(), local_.x_min_m, local_.x_max_m, kHandOvershoot_m));
        out->set_event(event_);
      }
    }
  }
  out->set_t_s(sp.t_s() + cfg_.timing.control_dt_s);
  const physics::ArmWorld& world = sim_->world();
  out->set_hand_x_m(world.hand_x_m());
  out->set_hand_xdot_m_s(world.hand_xdot_m_s());
  out->set_state(arm_state());
  out->set_source_stamp_s(monotonic_s());
}

}  // namespace vrl::net
