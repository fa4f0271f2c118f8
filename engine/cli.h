// The `bsac` command-line program: parses the command line and dispatches to a subcommand.
#pragma once

#include <iosfwd>

#include "vecenv/mujoco_version.h"

namespace bsac::engine {

// Runs the program as `bsac argv[1..]` and returns the process exit code. `mujoco` is the
// MuJoCo version pair to check before anything else runs (the real one in main()); output goes
// to `out`, errors to `err`.
int RunCli(int argc, const char* const* argv, const vecenv::MujocoVersion& mujoco,
           std::ostream& out, std::ostream& err);

}  // namespace bsac::engine
