#include "vecenv/model.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace bsac::vecenv {
namespace {

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    const char* old = std::getenv(name);
    if (old != nullptr) old_ = old;
    had_ = old != nullptr;
    setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (had_) {
      setenv(name_, old_.c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

TEST(Model, DefaultAssetDirIsTheProjectFolder) {
  ScopedEnv env("BSAC_ASSET_DIR", "");
  EXPECT_EQ(AssetDir(), std::string(BSAC_SOURCE_DIR) + "/vecenv/assets");
  EXPECT_EQ(AssetPath("hopper.xml"), AssetDir() + "/hopper.xml");
}

TEST(Model, LoadsAShippedModel) {
  const auto model = LoadModel(AssetPath("hopper.xml"));
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->nq, 6);
  EXPECT_EQ(model->nu, 3);
}

TEST(Model, EnvironmentVariableOverridesAndMissingFileIsExplained) {
  ScopedEnv env("BSAC_ASSET_DIR", "/nonexistent/assets");
  EXPECT_EQ(AssetDir(), "/nonexistent/assets");
  try {
    LoadModel(AssetPath("hopper.xml"));
    FAIL() << "a missing file must throw";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("/nonexistent/assets/hopper.xml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("BSAC_ASSET_DIR"), std::string::npos) << msg;
  }
}

TEST(Model, CompileErrorCarriesMujocoMessage) {
  const std::string path = ::testing::TempDir() + "/broken_model.xml";
  FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("<mujoco><worldbody><geom type=\"nosuchtype\"/></worldbody></mujoco>", f);
  std::fclose(f);
  try {
    LoadModel(path);
    FAIL() << "a broken file must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace bsac::vecenv
