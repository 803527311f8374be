// ArmWorld hides inert geoms from MuJoCo to save their per-step kinematics; geoms that can
// touch must stay, or a model with contacts would silently lose them.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>

#include "helpers.h"
#include "vrl/physics/arm_world.h"

namespace vrl::physics {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void replace(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

// arm.xml with contacts on, a collidable hand box and a wall 1 cm in front of it
std::string walled_model() {
  std::string xml = read_file(testing::arm_params(false).model_path);
  replace(xml, "<flag contact=\"disable\"/>", "");
  replace(xml, "<geom type=\"box\" size=\"0.05 0.05 0.03\"/>",
          "<geom type=\"box\" size=\"0.05 0.05 0.03\" contype=\"1\" conaffinity=\"1\"/>");
  replace(xml, "<body name=\"base\"",
          "<geom name=\"wall\" type=\"box\" pos=\"0.07 0 0.7\" size=\"0.01 0.2 0.2\" contype=\"1\" "
          "conaffinity=\"1\"/>\n    <body name=\"base\"");
  return xml;
}

double hand_after_push(const std::string& model_path) {
  ArmParams p = testing::arm_params(false);
  p.model_path = model_path;
  ArmWorld w(p);
  w.command_hand(0.1);
  w.step(1.0);
  return w.hand_x_m();
}

TEST(Geoms, ContactsStayWhereGeomsCanTouch) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("vrl_physics_walled_" + std::to_string(::getpid()) + ".xml");
  {
    std::ofstream out(path);
    out << walled_model();
    ASSERT_TRUE(out.good()) << "cannot write " << path;
  }
  const double walled = hand_after_push(path.string());
  std::filesystem::remove(path);
  // the bundled model (contacts off) reaches the set point; the wall holds the hand back
  EXPECT_NEAR(hand_after_push(testing::arm_params(false).model_path), 0.1, 1e-3);
  EXPECT_LT(walled, 0.03);
}

}  // namespace
}  // namespace vrl::physics
