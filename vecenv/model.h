// Model files: task name -> file name -> asset folder -> compiled mjModel, shared read-only by
// all environments of a pool.
#pragma once

#include <memory>
#include <string>
#include <string_view>

struct mjModel_;
typedef struct mjModel_ mjModel;  // NOLINT: MuJoCo's own spelling

namespace bsac::vecenv {

// The folder the task models are read from: $BSAC_ASSET_DIR when set and non-empty, else the
// project's vecenv/assets folder as configured at build time.
std::string AssetDir();

// AssetDir() + "/" + file.
std::string AssetPath(std::string_view file);

// Compiles an MJCF file. Throws std::runtime_error naming the path (and, for a missing file,
// the asset folder and how to override it) or carrying MuJoCo's compiler message.
std::shared_ptr<const mjModel> LoadModel(const std::string& path);

}  // namespace bsac::vecenv
