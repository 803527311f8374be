#include "vrl/core/data_dir.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>

#include "vrl/core/check.h"

namespace vrl::core {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// VRL_DATA_DIR for the test's length only
struct DataDirVariable {
  explicit DataDirVariable(const std::string& value) { ::setenv("VRL_DATA_DIR", value.c_str(), 1); }
  ~DataDirVariable() { ::unsetenv("VRL_DATA_DIR"); }
};

// from the test program in the build folder: build/share/vrl, laid out as an install prefix's
TEST(DataDir, IsFoundAboveTheCodesOwnFile) {
  ::unsetenv("VRL_DATA_DIR");
  const fs::path dir = data_dir();
  EXPECT_EQ(dir.filename(), "vrl");
  EXPECT_EQ(dir.parent_path().filename(), "share");
  EXPECT_TRUE(fs::is_regular_file(data_path("models/arm.xml")));
  EXPECT_TRUE(fs::is_regular_file(data_path("models/arm_pole.xml")));
  EXPECT_TRUE(fs::is_regular_file(data_path("web/public/index.html")));
}

TEST(DataDir, TheVariableWinsAndIsChecked) {
  const fs::path tmp = fs::temp_directory_path() / ("vrl_data_dir_" + std::to_string(::getpid()));
  fs::create_directories(tmp / "models");
  {
    DataDirVariable v(tmp.string());
    EXPECT_EQ(data_dir(), tmp.string());
    EXPECT_EQ(data_path("models/arm.xml"), (tmp / "models" / "arm.xml").string());
  }
  fs::remove_all(tmp / "models");
  {
    DataDirVariable v(tmp.string());
    try {
      data_dir();
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("VRL_DATA_DIR is '" + tmp.string() + "', which holds no models/ folder"));
    }
  }
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace vrl::core
