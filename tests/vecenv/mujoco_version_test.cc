#include "vecenv/mujoco_version.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <stdexcept>

namespace bsac::vecenv {
namespace {

TEST(MujocoVersion, BuildAndLibraryAre222) {
  const MujocoVersion v = CurrentMujocoVersion();
  EXPECT_EQ(v.header, 222);
  EXPECT_EQ(v.library, 222);
  EXPECT_NO_THROW(CheckMujocoVersion(v));
}

TEST(MujocoVersion, Formats) {
  EXPECT_EQ(FormatMujocoVersion(222), "2.2.2");
  EXPECT_EQ(FormatMujocoVersion(231), "2.3.1");
}

TEST(MujocoVersion, MismatchNamesBothVersions) {
  try {
    CheckMujocoVersion({222, 231});
    FAIL() << "a mismatch must throw";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("2.2.2"), std::string::npos) << message;
    EXPECT_NE(message.find("2.3.1"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace bsac::vecenv
