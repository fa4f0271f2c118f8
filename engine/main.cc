#include <unistd.h>

#include <cstdio>
#include <iostream>

#include "engine/cli.h"
#include "engine/trainer.h"

int main(int argc, char** argv) {
  const int code = bsac::engine::RunCli(argc, argv, bsac::vecenv::CurrentMujocoVersion(),
                                        std::cout, std::cerr);
  if (code == bsac::engine::kExitWriteFailed) {
    // HDF5's shutdown crashes on a dataset whose close failed in a write error (disk full), and
    // there is nothing left to flush: every file of the run is complete or removed.
    std::cout.flush();
    std::fflush(nullptr);
    _exit(code);
  }
  return code;
}
