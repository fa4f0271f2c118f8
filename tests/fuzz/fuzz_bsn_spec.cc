// The BSN TOML spec parser and validator. A parsed spec must round-trip through its own TOML.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>

#include "algo/bsn.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  const int action_size = in.ConsumeIntegralInRange(1, 24);
  const std::string text = in.ConsumeRemainingBytesAsString();
  std::optional<bsac::algo::BsnSpec> parsed;
  try {
    parsed = bsac::algo::ParseBsnToml(text, action_size, "fuzz.toml");
  } catch (const std::exception&) {
    return 0;  // a clear error is the expected outcome
  }
  const bsac::algo::BsnSpec& spec = *parsed;
  const std::string again = bsac::algo::ParseBsnToml(spec.ToToml(), action_size, "again")
                                .ToToml();
  if (again != spec.ToToml()) {
    std::fprintf(stderr, "BSN spec does not round-trip:\n%s\n---\n%s\n", spec.ToToml().c_str(),
                 again.c_str());
    std::abort();
  }
  spec.ToText();
  spec.ToDot();
  return 0;
}
