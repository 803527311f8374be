#pragma once
// The device node: the simulated haptic device behind the protocol.

#include <memory>

#include "vrl/devices/input_device.h"
#include "vrl/net/sensor_node.h"

namespace vrl::net {

/// The device node: the simulated haptic device, sampling the hand truth it is sent with
/// noise from its own stream, seeded envs::sensor_seed(run seed) as in the embedded run.
class DeviceNode final : public SensorNode<devices::SimHapticDevice> {
 public:
  explicit DeviceNode(EventLog& log) : SensorNode(log, "device") {}
  pb::Role role() const override { return pb::DEVICE; }

 private:
  std::unique_ptr<devices::SimHapticDevice> make(const experiment::Config& config) const override;
  bool is_period(const pb::Envelope& request) const override { return request.has_device_input(); }
  void answer(const pb::Envelope& request, pb::Envelope& reply) override;
};

}  // namespace vrl::net
