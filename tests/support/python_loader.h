// Test support: the env action tools/load_checkpoint.py (h5py and numpy, no code of ours)
// computes for a checkpoint and an observation, for comparison with the C++ policy's.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/process.h"

namespace bsac::testing {

// The env action, or nullopt when Debian's /usr/bin/python3 with h5py and numpy is missing.
// The script's failure is a test failure (ADD_FAILURE) and returns an empty action.
inline std::optional<std::vector<double>> PythonLoaderAction(const std::string& checkpoint,
                                                             const std::vector<float>& obs) {
  const char* python = "/usr/bin/python3";
  if (access(python, X_OK) != 0 ||
      RunProcess({python, "-c", "import h5py, numpy"}).exit_code != 0) {
    return std::nullopt;
  }
  std::string arg;
  for (size_t j = 0; j < obs.size(); ++j) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", obs[j]);
    if (j > 0) arg += ',';
    arg += buf;
  }
  const auto py = RunProcess({python, std::string(BSAC_SOURCE_DIR) + "/tools/load_checkpoint.py",
                              checkpoint, "--obs", arg});
  if (py.exit_code != 0) {
    ADD_FAILURE() << "load_checkpoint.py failed: " << py.err;
    return std::vector<double>{};
  }
  std::vector<double> out;
  std::istringstream in(py.out);
  for (double v; in >> v;) out.push_back(v);
  return out;
}

}  // namespace bsac::testing
