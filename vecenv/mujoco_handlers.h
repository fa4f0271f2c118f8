// MuJoCo's global error and warning hooks, installed once per process. MuJoCo's defaults print,
// wait for Enter and exit; ours throw (errors) and log without blocking (warnings).
#pragma once

#include <cstdint>

namespace bsac::vecenv {

// Installs mju_user_error (throws std::runtime_error "MuJoCo error: ...") and mju_user_warning
// (counts, prints the first kMaxPrintedWarnings to stderr). Thread-safe and idempotent
// (std::call_once); every Env constructor calls it. An error thrown from inside mj_step leaves
// that mjData in an unspecified state.
void InstallMujocoHandlers();

// Warnings that MuJoCo reported through mju_user_warning since the process started.
std::uint64_t MujocoWarningCount();

inline constexpr int kMaxPrintedWarnings = 20;

}  // namespace bsac::vecenv
