#pragma once
// What the device node and the tracker node share.

#include <memory>
#include <string>
#include <string_view>

#include "vrl/core/rng.h"
#include "vrl/experiment/config.h"
#include "vrl/net/node.h"

namespace vrl::net {

/// A node that plays one simulated sensor (devices::SimHapticDevice, devices::SimTracker): the
/// sensor is built at each session from the learner's config, with its own noise stream seeded
/// envs::sensor_seed(run seed) as in the embedded run; a Stop deactivates it until the next
/// session; a TrialStart restarts its schedule, as the embedded environments do at each trial.
/// A subclass builds the sensor and answers the one request of its period.
template <class Sensor>
class SensorNode : public NodeLogic {
 public:
  std::string open(const pb::Hello& hello) final;
  void handle(const pb::Envelope& request, double now_s, pb::Envelope& reply) final;
  void stop(std::string_view reason) final;
  std::string_view state() const final;

 protected:
  /// `what` names the node in replies and in the log: "device", "tracker".
  SensorNode(EventLog& log, std::string_view what) : log_(log), what_(what) {}
  /// The sensor for a run's config; throws core::InputError for a bad one.
  virtual std::unique_ptr<Sensor> make(const experiment::Config& config) const = 0;
  /// Whether `request` is the sensor's request of a control period.
  virtual bool is_period(const pb::Envelope& request) const = 0;
  /// Answers the period's request (the session has a sensor and is not stopped).
  virtual void answer(const pb::Envelope& request, pb::Envelope& reply) = 0;

  Sensor& sensor() { return *sensor_; }
  core::Rng& rng() { return rng_; }

 private:
  EventLog& log_;
  std::string_view what_;
  std::unique_ptr<Sensor> sensor_;
  core::Rng rng_;
  bool stopped_ = false;
};

}  // namespace vrl::net
