// Test support: run a program of ours as a child process and collect what it printed.
#pragma once

#include <string>
#include <vector>

namespace bsac::testing {

struct ProcessResult {
  int exit_code = -1;    // the exit status, or -1 when the process was killed
  int signal = 0;        // the signal that killed it, 0 when it exited
  std::string out;       // standard output
  std::string err;       // standard error
};

// Runs argv[0] with arguments argv[1..] (no shell), standard input closed, and waits for it.
ProcessResult RunProcess(const std::vector<std::string>& argv);

// Path of the `bsac` executable of this build.
std::string BsacBinary();

}  // namespace bsac::testing
