#include "vecenv/mujoco_handlers.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace bsac::vecenv {
namespace {

TEST(MujocoHandlers, InstalledOnceFromManyThreads) {
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([] { InstallMujocoHandlers(); });
  for (auto& t : threads) t.join();
  EXPECT_NE(mju_user_error, nullptr);
  EXPECT_NE(mju_user_warning, nullptr);
}

TEST(MujocoHandlers, ErrorsThrowInsteadOfWaitingForEnter) {
  InstallMujocoHandlers();
  try {
    mju_error("test error 17");
    FAIL() << "mju_error returned";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("test error 17"), std::string::npos) << e.what();
  }
}

TEST(MujocoHandlers, WarningsAreCounted) {
  InstallMujocoHandlers();
  const std::uint64_t before = MujocoWarningCount();
  mju_warning("test warning");
  EXPECT_EQ(MujocoWarningCount(), before + 1);
}

}  // namespace
}  // namespace bsac::vecenv
