#include "vrl/safety/supervisor.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "vrl/core/config.h"

namespace vrl::safety {

void validate(const SafetyParams& p) {
  core::require(p.call_timeout_s >= 0.01 && p.call_timeout_s <= 600.0, "safety.call_timeout_s", "in [0.01, 600]",
                p.call_timeout_s);
  core::require(p.max_tracking_error_m > 0.0 && p.max_tracking_error_m <= 1.0, "safety.max_tracking_error_m",
                "in (0, 1]", p.max_tracking_error_m);
  core::require(p.max_measure_age_s > 0.0 && p.max_measure_age_s <= 10.0, "safety.max_measure_age_s", "in (0, 10]",
                p.max_measure_age_s);
  core::require(p.workspace_x_m > 0.0 && p.workspace_x_m <= 5.0, "safety.workspace_x_m", "in (0, 5]",
                p.workspace_x_m);
  core::require(p.max_overrun_s > 0.0 && p.max_overrun_s <= 10.0, "safety.max_overrun_s", "in (0, 10]",
                p.max_overrun_s);
  core::require(p.max_late_periods >= 1 && p.max_late_periods <= 1000000, "safety.max_late_periods",
                "in [1, 1000000]", p.max_late_periods);
}

double steady_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void CallMonitor::enter(int piece, const char* what) {
  if (abandoned_.load()) throw Abandoned();
  started_s_.store(steady_now_s(), std::memory_order_relaxed);
  what_.store(what, std::memory_order_relaxed);
  piece_.store(piece, std::memory_order_release);
}

void CallMonitor::leave() { piece_.store(-1, std::memory_order_release); }

CallMonitor::Call CallMonitor::current() const {
  Call c;
  c.piece = piece_.load(std::memory_order_acquire);
  c.what = what_.load(std::memory_order_relaxed);
  c.started_s = started_s_.load(std::memory_order_relaxed);
  return c;
}

Supervisor::Supervisor(const SafetyParams& p) : p_(p) { validate(p); }

int Supervisor::add(std::string name, robot::Arm& arm) {
  monitor_.add_name(name);
  pieces_.push_back({std::move(name), &arm, nullptr, nullptr, false});
  return static_cast<int>(pieces_.size()) - 1;
}

int Supervisor::add(std::string name, devices::InputDevice& device) {
  monitor_.add_name(name);
  pieces_.push_back({std::move(name), nullptr, &device, nullptr, false});
  return static_cast<int>(pieces_.size()) - 1;
}

int Supervisor::add(std::string name, devices::MotionTracker& tracker) {
  monitor_.add_name(name);
  pieces_.push_back({std::move(name), nullptr, nullptr, &tracker, false});
  return static_cast<int>(pieces_.size()) - 1;
}

int Supervisor::add(std::string name) {
  monitor_.add_name(name);
  pieces_.push_back({std::move(name), nullptr, nullptr, nullptr, false});
  return static_cast<int>(pieces_.size()) - 1;
}

std::string_view Supervisor::name(int piece) const {
  if (piece < 0 || piece >= static_cast<int>(pieces_.size())) return {};
  return pieces_[static_cast<std::size_t>(piece)].name;
}

bool Supervisor::check_arm(const robot::HandMeasurement& m, double t_s, double x_command_m, bool warmup) {
  const double x = m.hand.x_m;
  std::string why;
  if (!m.valid) {
    why = "arm: its measurement of the hand is not valid";
  } else if (!std::isfinite(x) || !std::isfinite(m.hand.xdot_m_s) || !std::isfinite(m.t_s)) {
    why = fmt::format("arm: its measurement of the hand is not finite (x {:.4f} m, velocity {:.4f} m/s, time {:.4f} s)", x,
                      m.hand.xdot_m_s, m.t_s);
  } else if (std::abs(x) > p_.workspace_x_m) {
    why = fmt::format("arm: the measured hand at x = {:.4f} m is outside the workspace |x| <= {} m "
                      "(safety.workspace_x_m)", x, p_.workspace_x_m);
  } else if (!warmup && t_s - m.t_s > p_.max_measure_age_s) {
    why = fmt::format("arm: its measurement is stale: stamped {:.4f} s, {:.4f} s before trial time {:.4f} s "
                      "(safety.max_measure_age_s = {} s)", m.t_s, t_s - m.t_s, t_s, p_.max_measure_age_s);
  } else if (!warmup && m.t_s - t_s > p_.max_measure_age_s) {
    why = fmt::format("arm: its measurement is stamped {:.4f} s, {:.4f} s after trial time {:.4f} s: the arm's "
                      "clock is not the trial's", m.t_s, m.t_s - t_s, t_s);
  } else if (!warmup && std::abs(x - x_command_m) > p_.max_tracking_error_m) {
    why = fmt::format("arm: tracking error {:.4f} m (hand {:.4f} m, set point {:.4f} m) exceeds "
                      "safety.max_tracking_error_m = {} m", std::abs(x - x_command_m), x, x_command_m,
                      p_.max_tracking_error_m);
  } else {
    return true;
  }
  safety_stop(why);
  return false;
}

void Supervisor::estop_piece(Piece& p, std::string_view reason) {
  if (p.stopped) return;
  p.stopped = true;
  if (p.arm != nullptr) p.arm->estop(reason);
  if (p.device != nullptr) p.device->estop(reason);
  if (p.tracker != nullptr) p.tracker->estop(reason);
}

void Supervisor::safety_stop(std::string_view reason, int last) {
  if (reason_.empty()) reason_ = std::string(reason.empty() ? "safety stop" : reason);
  estop_all(reason, last);
}

void Supervisor::estop_all(std::string_view reason, int last) {
  for (int i = 0; i < static_cast<int>(pieces_.size()); ++i) {
    if (i != last) estop_piece(pieces_[static_cast<std::size_t>(i)], reason);
  }
  if (last >= 0 && last < static_cast<int>(pieces_.size())) estop_piece(pieces_[static_cast<std::size_t>(last)], reason);
}

void Supervisor::begin_trial() {
  if (!reason_.empty()) return;
  for (auto& p : pieces_) p.stopped = false;
}

void Supervisor::deactivate_all() {
  for (auto& p : pieces_) {
    if (p.stopped) continue;
    p.stopped = true;
    if (p.arm != nullptr) p.arm->deactivate();
    if (p.device != nullptr) p.device->deactivate();
    if (p.tracker != nullptr) p.tracker->deactivate();
  }
}

namespace {
std::atomic<int> g_abandoned{0};
}  // namespace

int abandoned_threads() { return g_abandoned.load(); }
void count_abandoned_thread() { g_abandoned.fetch_add(1); }

}  // namespace vrl::safety
