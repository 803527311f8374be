#include "vrl/devices/lifecycle.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace vrl::devices {
namespace {

using ::testing::HasSubstr;

TEST(Lifecycle, NamesAreLowerCase) {
  EXPECT_EQ(to_string(Lifecycle::kUnconfigured), "unconfigured");
  EXPECT_EQ(to_string(Lifecycle::kInactive), "inactive");
  EXPECT_EQ(to_string(Lifecycle::kActive), "active");
  EXPECT_EQ(to_string(Lifecycle::kError), "error");
}

TEST(Lifecycle, ConfigureActivateDeactivate) {
  LifecycleState s;
  EXPECT_EQ(s.state(), Lifecycle::kUnconfigured);
  EXPECT_TRUE(s.configure());
  EXPECT_EQ(s.state(), Lifecycle::kInactive);
  EXPECT_TRUE(s.activate());
  EXPECT_TRUE(s.activate());  // no-op when already active
  EXPECT_EQ(s.state(), Lifecycle::kActive);
  EXPECT_TRUE(s.deactivate());
  EXPECT_TRUE(s.deactivate());
  EXPECT_EQ(s.state(), Lifecycle::kInactive);
  EXPECT_TRUE(s.error().empty());
}

TEST(Lifecycle, ActivateBeforeConfigureIsAFault) {
  LifecycleState s;
  EXPECT_FALSE(s.activate());
  EXPECT_EQ(s.state(), Lifecycle::kError);
  EXPECT_THAT(std::string(s.error()), HasSubstr("unconfigured"));
}

TEST(Lifecycle, ConfigureWhileActiveIsAFault) {
  LifecycleState s;
  s.configure();
  s.activate();
  EXPECT_FALSE(s.configure());
  EXPECT_EQ(s.state(), Lifecycle::kError);
  EXPECT_THAT(std::string(s.error()), HasSubstr("while active"));
}

TEST(Lifecycle, FirstFaultIsKeptAndConfigureRecovers) {
  LifecycleState s;
  s.configure();
  s.activate();
  s.fault("cable unplugged");
  s.fault("later consequence");
  EXPECT_EQ(s.error(), "cable unplugged");
  EXPECT_FALSE(s.activate());
  s.deactivate();
  EXPECT_EQ(s.state(), Lifecycle::kError);
  EXPECT_TRUE(s.configure());
  EXPECT_EQ(s.state(), Lifecycle::kInactive);
  EXPECT_TRUE(s.error().empty());
}

TEST(Lifecycle, LongMessageIsTruncated) {
  LifecycleState s;
  s.fault(std::string(1000, 'x'));
  EXPECT_EQ(s.error().size(), LifecycleState::kMaxMessage);
}

}  // namespace
}  // namespace vrl::devices
