#include "vecenv/model.h"

#include <mujoco/mujoco.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "vecenv/mujoco_handlers.h"

#ifndef BSAC_DEFAULT_ASSET_DIR
#error "BSAC_DEFAULT_ASSET_DIR must name the vecenv/assets folder (set in vecenv/CMakeLists.txt)"
#endif

namespace bsac::vecenv {

std::string AssetDir() {
  const char* env = std::getenv("BSAC_ASSET_DIR");
  if (env != nullptr && env[0] != '\0') return env;
  return BSAC_DEFAULT_ASSET_DIR;
}

std::string AssetPath(std::string_view file) { return AssetDir() + "/" + std::string(file); }

std::shared_ptr<const mjModel> LoadModel(const std::string& path) {
  InstallMujocoHandlers();
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("model file " + path + " not found (asset folder " + AssetDir() +
                             "; set BSAC_ASSET_DIR to the folder holding the task .xml files)");
  }
  char error[1024] = "";
  mjModel* model = nullptr;
  {
    // The 2.2 XML compiler keeps global state; compile one file at a time.
    static std::mutex compile_mutex;
    std::lock_guard<std::mutex> lock(compile_mutex);
    model = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  }
  if (model == nullptr) {
    throw std::runtime_error("cannot compile model file " + path + ": " + error);
  }
  return std::shared_ptr<const mjModel>(model, [](const mjModel* m) {
    mj_deleteModel(const_cast<mjModel*>(m));
  });
}

}  // namespace bsac::vecenv
