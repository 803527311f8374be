#include "vrl/devices/lifecycle.h"

#include <algorithm>

namespace vrl::devices {

std::string_view to_string(Lifecycle s) {
  switch (s) {
    case Lifecycle::kUnconfigured:
      return "unconfigured";
    case Lifecycle::kInactive:
      return "inactive";
    case Lifecycle::kActive:
      return "active";
    case Lifecycle::kError:
      return "error";
  }
  return "unknown";
}

bool LifecycleState::configure() {
  if (state_ == Lifecycle::kActive) {
    fault("configure() called while active; deactivate first");
    return false;
  }
  state_ = Lifecycle::kInactive;
  length_ = 0;
  return true;
}

bool LifecycleState::activate() {
  switch (state_) {
    case Lifecycle::kInactive:
      state_ = Lifecycle::kActive;
      return true;
    case Lifecycle::kActive:
      return true;
    case Lifecycle::kUnconfigured:
      fault("activate() called while unconfigured; configure first");
      return false;
    case Lifecycle::kError:
      return false;
  }
  return false;
}

bool LifecycleState::deactivate() {
  if (state_ == Lifecycle::kActive) state_ = Lifecycle::kInactive;
  return state_ != Lifecycle::kActive;
}

void LifecycleState::fault(std::string_view message) {
  // the first fault is the root cause; later ones are usually its consequences
  if (state_ == Lifecycle::kError) return;
  state_ = Lifecycle::kError;
  length_ = std::min(message.size(), kMaxMessage);
  std::copy_n(message.data(), length_, message_.data());
}

}  // namespace vrl::devices
