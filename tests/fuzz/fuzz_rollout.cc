// The rollout reader (bsac-rollout trajectory files).
#include <exception>
#include <string>

#include "io/rollout_file.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  bsac::fuzz::Seeds();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      bsac::fuzz::DamagedCopy(bsac::fuzz::Seeds().rollout, "rollout.h5", data, size);
  try {
    const bsac::io::Rollout rollout = bsac::io::ReadRollout(path);
    (void)rollout.steps;
  } catch (const std::exception&) {
  }
  return 0;
}
