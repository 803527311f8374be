#pragma once
// The robot arm as the learner's environment sees it: set points in, measured hand out.

#include <cstdint>
#include <string>
#include <string_view>

#include "vrl/robot/min_jerk.h"

namespace vrl::robot {

/// Lifecycle of an arm. Commands are accepted only when kActive. Any fault moves the arm to
/// kFault, where it holds still and refuses motion until deactivated and activated again.
enum class ArmState { kInactive, kActive, kFault };

std::string_view to_string(ArmState s);

/// A hand set point along x, stamped at its source.
struct SetPoint {
  double t_s = 0.0;  ///< time the hand should reach the point
  std::uint64_t seq = 0;
  HandSample target;
};

/// The measured hand. `valid` is false when the measurement cannot be trusted.
struct HandMeasurement {
  double t_s = 0.0;
  HandSample hand;
  bool valid = false;
};

/// An arm whose hand is commanded along x every set-point period. Implementations: IdealArm
/// (follows the plan exactly), the MuJoCo servo arm, and network bridges to real controllers.
class Arm {
 public:
  virtual ~Arm() = default;
  /// Brings the arm to kActive with the hand at `home_x_m`.
  virtual void activate(double home_x_m) = 0;
  virtual void deactivate() = 0;
  /// Sends one set point. A non-finite target or a non-increasing sequence faults the arm.
  virtual void command(const SetPoint& sp) = 0;
  virtual HandMeasurement measure() const = 0;
  virtual ArmState state() const = 0;
  /// Why the arm faulted; empty otherwise.
  virtual std::string_view fault() const = 0;
};

/// The ideal robot of the paper's simulation condition: the hand is exactly at each set point.
class IdealArm final : public Arm {
 public:
  void activate(double home_x_m) override;
  void deactivate() override { state_ = ArmState::kInactive; }
  void command(const SetPoint& sp) override;
  HandMeasurement measure() const override;
  ArmState state() const override { return state_; }
  std::string_view fault() const override { return fault_; }

 private:
  ArmState state_ = ArmState::kInactive;
  SetPoint last_;
  bool have_seq_ = false;
  std::string fault_;
};

}  // namespace vrl::robot
