// Bad parameters and files become InputError with a message that names the problem.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "helpers.h"
#include "vrl/core/check.h"
#include "vrl/physics/arm_world.h"

namespace vrl::physics {
namespace {

using testing::arm_params;
using ::testing::HasSubstr;

std::string error_of(const ArmParams& p) {
  try {
    ArmWorld w(p);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Params, DefaultsAreValid) {
  EXPECT_NO_THROW(validate(arm_params(false)));
  EXPECT_NO_THROW(validate(arm_params(true)));
  ArmParams p;
  p.model_path = bundled_model_path(true);
  p.pole.enabled = true;
  EXPECT_NO_THROW(ArmWorld{p});
}

TEST(Params, NamesTheBadField) {
  ArmParams p = arm_params(true);
  p.pole.mass_kg = -1;
  EXPECT_EQ(error_of(p), "physics: pole.mass_kg must be > 0 (got -1)");

  p = arm_params(false);
  p.timestep_s = 0;
  EXPECT_EQ(error_of(p), "physics: timestep_s must be > 0 (got 0)");

  p = arm_params(false);
  p.servo.bandwidth_hz = 0;
  EXPECT_EQ(error_of(p), "physics: servo.bandwidth_hz must be > 0 (got 0)");

  p = arm_params(false);
  p.servo.bandwidth_hz = 80;
  EXPECT_THAT(error_of(p), HasSubstr("servo.bandwidth_hz must be <= 0.05 / timestep_s"));

  p = arm_params(false);
  p.servo.command_delay_s = 0.0155;
  EXPECT_THAT(error_of(p), HasSubstr("servo.command_delay_s must be a whole number of timesteps"));

  p = arm_params(true);
  p.pole.hinge_damping_Nms = -0.1;
  EXPECT_EQ(error_of(p), "physics: pole.hinge_damping_Nms must be >= 0 (got -0.1)");

  p = arm_params(false);
  p.home_x_m = 0.5;
  EXPECT_THAT(error_of(p), HasSubstr("physics: home_x_m must be in ["));
}

TEST(Params, TheFrictionTorqueMustBeStableInExplicitSteps) {
  ArmParams p = arm_params(true);
  p.pole.friction_model = FrictionModel::kTorque;
  p.pole.hinge_friction_Nm = 10.0;
  p.pole.friction_velocity_rad_s = 1e-3;
  EXPECT_THAT(error_of(p), HasSubstr("physics: pole.friction_velocity_rad_s must be >= 2 hinge_friction_Nm "
                                     "timestep_s / inertia = "));
  EXPECT_THAT(error_of(p), HasSubstr("(got 0.001)"));
  p.pole.friction_velocity_rad_s = 0.5;
  EXPECT_NO_THROW(ArmWorld{p});
  p.pole.friction_velocity_rad_s = 0.0;
  EXPECT_EQ(error_of(p), "physics: pole.friction_velocity_rad_s must be in (0, 1] (got 0)");
  FrictionModel f{};
  EXPECT_THROW(from_string("coulomb", f), core::InputError);
  from_string("torque", f);
  EXPECT_EQ(f, FrictionModel::kTorque);
  EXPECT_EQ(to_string(FrictionModel::kConstraint), "constraint");
}

TEST(Params, MissingOrBrokenModel) {
  ArmParams p = arm_params(false);
  p.model_path = "x.xml";
  EXPECT_EQ(error_of(p), "physics: model file 'x.xml' not found");
  // a folder or a device is named as what it is
  p.model_path = std::filesystem::temp_directory_path().string();
  EXPECT_EQ(error_of(p), "physics: model file '" + p.model_path + "' is a folder, not a model file");
  p.model_path = "/dev/zero";
  EXPECT_EQ(error_of(p), "physics: model file '/dev/zero' is not a regular file");

  const auto path = std::filesystem::temp_directory_path() / ("vrl_physics_broken_model_" + std::to_string(::getpid()) + ".xml");
  {
    std::ofstream out(path);
    out << "<mujoco><worldbody><body><joint type=\"nonsense\"/></body></worldbody></mujoco>\n";
  }
  p.model_path = path.string();
  const std::string msg = error_of(p);
  std::filesystem::remove(path);
  EXPECT_THAT(msg, HasSubstr("physics: cannot load model '" + path.string() + "': "));
  EXPECT_THAT(msg, HasSubstr("nonsense"));  // MuJoCo's own text
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;  // on one line (issue 22 item 18)
  // a file that is not XML at all: MuJoCo's parse error spans lines
  {
    std::ofstream out(path);
    out << "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1::/usr/sbin:/usr/sbin/nologin\n";
  }
  const std::string not_xml = error_of(p);
  std::filesystem::remove(path);
  EXPECT_THAT(not_xml, HasSubstr("physics: cannot load model '" + path.string() + "': XML parse error"));
  EXPECT_EQ(not_xml.find('\n'), std::string::npos) << not_xml;
}

TEST(Params, ModelMustMatchPoleSetting) {
  ArmParams p = arm_params(false);
  p.pole.enabled = true;
  EXPECT_THAT(error_of(p), HasSubstr("has no joint 'pole'"));
  p = arm_params(true);
  p.pole.enabled = false;
  EXPECT_THAT(error_of(p), HasSubstr("has a joint 'pole'"));
}

TEST(Params, CommandsOutsideTheWorkspaceAreRejected) {
  ArmWorld w(arm_params(false));
  EXPECT_THROW(w.command_hand(0.6), core::InputError);
  EXPECT_THROW(w.command_hand(0.0, std::nan("")), core::InputError);
  EXPECT_THROW(w.reset(-0.9), core::InputError);
  EXPECT_NO_THROW(w.command_hand(0.2));
}

}  // namespace
}  // namespace vrl::physics
