#include "vecenv/mujoco_handlers.h"

#include <mujoco/mujoco.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>

namespace bsac::vecenv {
namespace {

std::atomic<std::uint64_t> warning_count{0};

void ThrowMujocoError(const char* msg) {
  throw std::runtime_error(std::string("MuJoCo error: ") + msg);
}

void LogMujocoWarning(const char* msg) {
  const std::uint64_t n = warning_count.fetch_add(1, std::memory_order_relaxed);
  if (n < kMaxPrintedWarnings) {
    std::fprintf(stderr, "MuJoCo warning: %s\n", msg);  // one call: lines do not interleave
  } else if (n == kMaxPrintedWarnings) {
    std::fprintf(stderr, "MuJoCo warning: further warnings are counted, not printed\n");
  }
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowMujocoError;
    mju_user_warning = LogMujocoWarning;
  });
}

std::uint64_t MujocoWarningCount() { return warning_count.load(std::memory_order_relaxed); }

}  // namespace bsac::vecenv
