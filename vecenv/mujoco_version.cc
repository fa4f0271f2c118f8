#include "vecenv/mujoco_version.h"

#include <mujoco/mujoco.h>

#include <stdexcept>

namespace bsac::vecenv {

MujocoVersion CurrentMujocoVersion() { return {mjVERSION_HEADER, mj_version()}; }

std::string FormatMujocoVersion(int version) {
  return std::to_string(version / 100) + "." + std::to_string(version / 10 % 10) + "." +
         std::to_string(version % 10);
}

void CheckMujocoVersion(const MujocoVersion& version) {
  if (version.header != version.library) {
    throw std::runtime_error(
        "MuJoCo version mismatch: built against headers " + FormatMujocoVersion(version.header) +
        " but running on library " + FormatMujocoVersion(version.library) +
        ". Rebuild against the installed libmujoco-dev, or install the MuJoCo library that "
        "matches the headers.");
  }
}

}  // namespace bsac::vecenv
