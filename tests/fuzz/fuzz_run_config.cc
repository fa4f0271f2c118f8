// The run-config reader (TOML over each algorithm's settings table). A configuration that reads
// and validates must round-trip through ToToml.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "engine/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  bsac::engine::RunConfig config;
  try {
    bsac::engine::ApplyToml(text, "fuzz.toml", config);
    config.Validate();
  } catch (const std::exception&) {
    return 0;
  }
  const std::string written = bsac::engine::ToToml(config);
  bsac::engine::RunConfig again(config.algo);
  try {
    bsac::engine::ApplyToml(written, "written.toml", again);
    again.Validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "written config does not read back: %s\n%s\n", e.what(),
                 written.c_str());
    std::abort();
  }
  if (bsac::engine::ToToml(again) != written) {
    std::fprintf(stderr, "config does not round-trip:\n%s\n---\n%s\n", written.c_str(),
                 bsac::engine::ToToml(again).c_str());
    std::abort();
  }
  return 0;
}
