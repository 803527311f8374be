#include "vrl/net/virtual_node.h"

#include <fmt/format.h>

#include "vrl/core/check.h"
#include "vrl/net/replies.h"

namespace vrl::net {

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

}  // namespace vrl::net
