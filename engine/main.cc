#include <iostream>

#include "engine/cli.h"

int main(int argc, char** argv) {
  return bsac::engine::RunCli(argc, argv, bsac::vecenv::CurrentMujocoVersion(), std::cout,
                              std::cerr);
}
