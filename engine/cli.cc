#include "engine/cli.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <ostream>
#include <stdexcept>

#include "engine/version.h"

namespace bsac::engine {
namespace {

std::string VersionText(const vecenv::MujocoVersion& mujoco) {
  return fmt::format("bsac {} ({} build, {})\nMuJoCo {}\n", kEngineVersion, kBuildType,
                     kCompiler, vecenv::FormatMujocoVersion(mujoco.library));
}

}  // namespace

int RunCli(int argc, const char* const* argv, const vecenv::MujocoVersion& mujoco,
           std::ostream& out, std::ostream& err) {
  try {
    vecenv::CheckMujocoVersion(mujoco);
  } catch (const std::exception& e) {
    err << "bsac: " << e.what() << "\n";
    return 1;
  }

  CLI::App app{"bsac: train Bayesian Soft Actor-Critic and its baselines on MuJoCo, on the CPU.",
               "bsac"};
  app.set_version_flag("-V,--version", [&] { return VersionText(mujoco); },
                       "Print the engine and MuJoCo versions and exit");
  app.require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion&) {
    out << VersionText(mujoco);
    return 0;
  } catch (const CLI::ParseError& e) {
    // CLI11 sends --help to stdout (exit 0) and real errors to stderr (non-zero).
    return app.exit(e, out, err);
  }
  if (app.get_subcommands().empty()) {
    out << app.help();
    return 0;
  }
  return 0;
}

}  // namespace bsac::engine
