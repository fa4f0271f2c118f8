// Which program and machine ran a run: every `bsac train` and `bsac resume` appends a
// [[session]] table to the run folder's sessions.toml (time, step, commit, kernels, OpenBLAS
// core and its environment overrides, CPU, threads). A run resumed on another machine or under
// other kernels stays valid, but is no longer bit-identical to a fresh run of its seed; the file
// says where that happened.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace bsac::engine {

// Appends this process's session (action "train" or "resume", from `from_step` to the run's
// planned `steps`, `threads` threads) to dir/sessions.toml. Returns a note for the log when the kernels or OpenBLAS core
// differ from the run's first session, or when the existing file cannot be read (it is left as
// it is, and appended to); empty otherwise. Throws std::runtime_error when it cannot write.
std::string RecordSession(const std::filesystem::path& dir, const std::string& action,
                          int64_t from_step, int64_t steps, int threads);

// /proc/cpuinfo's first "model name" ("unknown CPU" without one).
std::string CpuModel();

// A note when OPENBLAS_CORETYPE chooses OpenBLAS's kernels instead of OpenBLAS itself (empty
// when it is unset).
std::string BlasOverrideNote();

}  // namespace bsac::engine
