#pragma once
// The tracker node: the simulated motion tracker behind the protocol.

#include <memory>

#include "vrl/devices/tracker.h"
#include "vrl/net/sensor_node.h"

namespace vrl::net {

/// The tracker node: the simulated motion tracker (devices::SimTracker), sampling the marker
/// truth it is sent with noise and dropouts from its own stream, seeded envs::sensor_seed(run
/// seed) as in the embedded envs::RealEnv, and answering with the frames delivered in the period.
/// The estimator is not here: it runs in the learner (envs::RealSpace), where RealEnv runs it.
class TrackerNode final : public SensorNode<devices::SimTracker> {
 public:
  explicit TrackerNode(EventLog& log) : SensorNode(log, "tracker") {}
  pb::Role role() const override { return pb::TRACKER; }
  /// The tracker's messages are new in version 2.
  std::uint32_t min_protocol() const override { return kTrackerProtocolVersion; }

 private:
  std::unique_ptr<devices::SimTracker> make(const experiment::Config& config) const override;
  bool is_period(const pb::Envelope& request) const override { return request.has_tracker_input(); }
  void answer(const pb::Envelope& request, pb::Envelope& reply) override;

  devices::TrackerFrame frame_;
};

}  // namespace vrl::net
