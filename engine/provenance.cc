#include "engine/provenance.h"

#include <fmt/format.h>
#include <unistd.h>

#include <toml++/toml.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "engine/version.h"
#include "kernels/gemm.h"
#include "kernels/isa.h"

namespace bsac::engine {
namespace fs = std::filesystem;
namespace {

std::string HostName() {
  char name[256] = {};
  return gethostname(name, sizeof(name) - 1) == 0 ? std::string(name) : std::string("unknown");
}

std::string Env(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr ? std::string(value) : std::string();
}

toml::date_time UtcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm t{};
  gmtime_r(&now, &t);
  return toml::date_time{toml::date{t.tm_year + 1900, t.tm_mon + 1, t.tm_mday},
                         toml::time{t.tm_hour, t.tm_min, t.tm_sec}, toml::time_offset{}};
}

}  // namespace

std::string RecordSession(const fs::path& dir, const std::string& action, int64_t from_step,
                          int64_t steps, int threads) {
  const fs::path path = dir / "sessions.toml";
  const std::string kernels = kernels::IsaName(kernels::ActiveIsa());
  const std::string blas_core = kernels::BlasCoreName();
  std::string note;
  const bool existed = fs::exists(path);
  if (existed) {
    try {
      const toml::table file = toml::parse_file(path.string());
      const toml::array* sessions = file["session"].as_array();
      const toml::table* first =
          sessions != nullptr && !sessions->empty() ? sessions->front().as_table() : nullptr;
      if (first == nullptr) throw std::runtime_error("it has no [[session]]");
      const std::string first_kernels = (*first)["kernels"].value_or(std::string("?"));
      const std::string first_core = (*first)["blas_core"].value_or(std::string("?"));
      if (first_kernels != kernels || first_core != blas_core) {
        note = fmt::format(
            "bsac: this run began with kernels {} and OpenBLAS core {} and goes on with {} and {}; "
            "it stays a valid run of its seed, but from step {} on not bit-identical to a fresh "
            "one (sessions.toml)",
            first_kernels, first_core, kernels, blas_core, from_step);
      }
    } catch (const std::exception& e) {
      note = fmt::format("bsac: cannot read {} ({}); appending this session to it", path.string(),
                         e.what());
    }
  }
  // Written line by line (a toml::table would sort the keys); toml++ quotes the strings.
  const auto quoted = [](const std::string& v) {
    std::ostringstream o;
    o << toml::value<std::string>(v);
    return o.str();
  };
  std::ostringstream text;
  if (!existed) {
    text << "# Every start and resume of this run: the program and machine that ran it from\n"
            "# from_step on, towards its planned steps (written by bsac train and bsac resume;\n"
            "# docs/sweep.md).\n";
  }
  text << "\n[[session]]\n"
       << "started = " << UtcNow() << "\n"
       << "action = " << quoted(action) << "\n"
       << "from_step = " << from_step << "\n"
       << "steps = " << steps << "\n"
       << "engine = " << quoted(kEngineVersion) << "\n"
       << "commit = " << quoted(GitCommit()) << "\n"
       << "build = " << quoted(fmt::format("{} build, {}", kBuildType, kCompiler)) << "\n"
       << "kernels = " << quoted(kernels) << "\n"
       << "blas_core = " << quoted(blas_core) << "\n"
       << "openblas_coretype = " << quoted(Env("OPENBLAS_CORETYPE")) << "\n"
       << "openblas_l2_size = " << quoted(Env("OPENBLAS_L2_SIZE")) << "\n"
       << "threads = " << threads << "\n"
       << "cpu = " << quoted(CpuModel()) << "\n"
       << "host = " << quoted(HostName()) << "\n";
  std::ofstream out(path, std::ios::app);
  out << text.str();
  out.flush();
  if (!out) throw std::runtime_error("cannot write " + path.string());
  return note;
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  }
  return "unknown CPU";
}

std::string BlasOverrideNote() {
  const std::string forced = Env("OPENBLAS_CORETYPE");
  if (forced.empty()) return {};
  return fmt::format(
      "bsac: OPENBLAS_CORETYPE={} makes OpenBLAS use its {} kernels rather than its own choice "
      "for this CPU (on AVX-512 machines, AVX2 kernels cost about a quarter of the update rate); "
      "unset it unless that is intended",
      forced, kernels::BlasCoreName());
}

}  // namespace bsac::engine
