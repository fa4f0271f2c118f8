// Shared pieces of the libFuzzer harnesses: a private scratch folder, real seed files made by
// a tiny training run, and a damage program that turns fuzz input into a damaged copy of a
// real HDF5 file (raw bytes, byte flips, or structural edits made through HDF5 itself).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace bsac::fuzz {

// A folder of this process's own (removed at exit).
const std::string& ScratchDir();

// Writes `size` bytes to ScratchDir()/name and returns its path.
std::string WriteScratch(const std::string& name, const uint8_t* data, size_t size);

// Files made once per process by `bsac train` (Hopper-v2, 16-unit networks, a few hundred
// steps) and `bsac rollout`.
struct SeedFiles {
  std::string checkpoint, replay, rollout;
};
const SeedFiles& Seeds();

// The damaged file the input describes, written to ScratchDir()/name; returns its path. The
// first byte picks the damage:
//   0: the rest of the input is the file (random bytes);
//   1: the seed with bytes replaced at offsets the input gives (flips of a real file);
//   2: the seed edited through HDF5: objects and attributes removed, moved or rewritten with
//      other values, shapes, dtypes and strings, dataset values overwritten (NaN included).
std::string DamagedCopy(const std::string& seed, const std::string& name, const uint8_t* data,
                        size_t size);

}  // namespace bsac::fuzz
