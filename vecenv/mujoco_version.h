// MuJoCo version check: the headers we compiled against must match the library we run on.
#pragma once

#include <string>

namespace bsac::vecenv {

// Versions are MuJoCo's integers: 222 means 2.2.2.
struct MujocoVersion {
  int header;   // mjVERSION_HEADER at compile time
  int library;  // mj_version() at run time
};

// The versions of this build and of the loaded libmujoco.
MujocoVersion CurrentMujocoVersion();

// "2.2.2" for 222.
std::string FormatMujocoVersion(int version);

// Throws std::runtime_error naming both versions when they differ.
void CheckMujocoVersion(const MujocoVersion& version);

}  // namespace bsac::vecenv
