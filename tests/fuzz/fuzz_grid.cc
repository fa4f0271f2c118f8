// The sweep's grid reader (base settings x axes x variants x references).
#include <exception>
#include <string>

#include "engine/sweep.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 4096) return 0;  // a grid's runs multiply: keep each input's work bounded
  const std::string path = bsac::fuzz::WriteScratch("grid.toml", data, size);
  try {
    const bsac::engine::Grid grid =
        bsac::engine::ReadGrid(path, bsac::fuzz::ScratchDir() + "/sweep");
    (void)grid.resolved_toml.size();
  } catch (const std::exception&) {
  }
  return 0;
}
