#pragma once
// A lab's own arm class as the tests write one: robot::Arm implemented by forwarding every call
// to another arm (the stand-in), so that a composition run through it must give the stand-in's
// run bit for bit. Tests derive from it to add a lab's own checks.

#include <string_view>

#include "vrl/robot/arm.h"

namespace vrl::test_util {

class ForwardingArm : public robot::Arm {
 public:
  explicit ForwardingArm(robot::Arm& inner) : inner_(inner) {}
  void configure() override { inner_.configure(); }
  void activate(double home_x_m) override { inner_.activate(home_x_m); }
  void deactivate() override { inner_.deactivate(); }
  void estop(std::string_view reason) override { inner_.estop(reason); }
  core::Lifecycle state() const override { return inner_.state(); }
  std::string_view error() const override { return inner_.error(); }
  void command(const robot::SetPoint& sp) override { inner_.command(sp); }
  robot::HandMeasurement measure() const override { return inner_.measure(); }

 protected:
  robot::Arm& inner() { return inner_; }

 private:
  robot::Arm& inner_;
};

}  // namespace vrl::test_util
