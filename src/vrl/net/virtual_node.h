#pragma once
// The virtual-space node: eq. (1) driven by the device's readings.

#include <memory>
#include <string_view>

#include "vrl/envs/spaces.h"
#include "vrl/net/node.h"

namespace vrl::net {

/// The virtual-space node: envs::VirtualSpace, the same class as in envs::VirtualEnv, fed with
/// the device readings it is sent (DeviceReading.stream_* at the device's rate, and the newest
/// reading at the period's end).
class VirtualNode final : public NodeLogic {
 public:
  explicit VirtualNode(EventLog& log) : log_(log) {}
  pb::Role role() const override { return pb::VIRTUAL; }
  std::string open(const pb::Hello& hello) override;
  void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) override;
  void stop(std::string_view reason) override;
  std::string_view state() const override;

 private:
  EventLog& log_;
  std::unique_ptr<envs::VirtualSpace> space_;
  bool stopped_ = false;
  bool in_trial_ = false;
};

}  // namespace vrl::net
