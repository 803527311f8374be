#pragma once
// Lifecycle shared by the hardware interfaces (input device, motion tracker).
//
// Transitions:
//
//   kUnconfigured --configure()--> kInactive --activate()--> kActive
//        ^                             ^                         |
//        |                             +-------deactivate()------+
//   (construction)
//
//   any state --fault(message)--> kError --configure()--> kInactive
//
// - configure() clears buffers and any fault; it is allowed from kUnconfigured, kInactive
//   and kError. Calling it while kActive is a fault (deactivate first).
// - activate() is allowed from kInactive; it is a no-op when already kActive and a fault
//   from kUnconfigured. From kError it does nothing (the fault stays until configure()).
// - deactivate() moves kActive to kInactive and is a no-op in every other state.
// - Reading data (InputDevice::latest, MotionTracker::poll) or commanding the device
//   (InputDevice::send_force) while not kActive is a fault.
// - A second fault keeps the first message: the first one is the root cause.

#include <array>
#include <cstddef>
#include <string_view>

namespace vrl::devices {

/// State of a hardware interface.
enum class Lifecycle { kUnconfigured, kInactive, kActive, kError };

/// Lower-case name of a state ("unconfigured", "inactive", "active", "error").
std::string_view to_string(Lifecycle s);

/// The state machine above, with the fault message held in a fixed buffer so that a fault
/// never allocates. Devices embed one and forward their lifecycle calls to it.
class LifecycleState {
 public:
  /// Longest kept fault message in characters; longer messages are truncated.
  static constexpr std::size_t kMaxMessage = 255;

  Lifecycle state() const { return state_; }
  /// The fault message, empty unless state() is kError.
  std::string_view error() const { return {message_.data(), length_}; }
  bool active() const { return state_ == Lifecycle::kActive; }

  /// Returns true when the machine is kInactive afterwards.
  bool configure();
  /// Returns true when the machine is kActive afterwards.
  bool activate();
  /// Returns true when the machine is not kActive afterwards.
  bool deactivate();
  /// Enters kError with `message` unless already in kError.
  void fault(std::string_view message);

 private:
  Lifecycle state_ = Lifecycle::kUnconfigured;
  std::array<char, kMaxMessage> message_{};
  std::size_t length_ = 0;
};

}  // namespace vrl::devices
