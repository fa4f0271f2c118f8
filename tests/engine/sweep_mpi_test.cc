// `bsac sweep` under Open MPI: two ranks share a grid and end with the checkpoints of the same
// runs made alone.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "io/h5_file.h"
#include "tests/support/files.h"
#include "tests/support/process.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::RunProcess;
using bsac::testing::FloatDatasets;
using bsac::testing::FreshDir;

TEST(SweepMpi, TwoRanksShareTheGridAndEndWithTheRunsAloneCheckpoints) {
  if (!fs::exists("/usr/bin/mpirun")) GTEST_SKIP() << "mpirun not installed (openmpi-bin)";
  // Shared memory without cross-memory attach, which containers forbid.
  setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 1);
  const fs::path dir = fs::path(::testing::TempDir()) / "sweep_mpi";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path grid = dir / "grid.toml";
  std::ofstream(grid) << "steps = 1500\neval_every = 500\neval_episodes = 1\nrandom_steps = 300\n"
                         "hidden = 32\nbatch = 64\nbsn = \"sac\"\n[axes]\n"
                         "env = [\"Hopper-v2\", \"Walker2d-v2\"]\nseed = [0, 1]\n";
  const fs::path out = dir / "out";
  const auto r = RunProcess({"/usr/bin/mpirun", "--allow-run-as-root", "--oversubscribe", "-np",
                             "2", BsacBinary(), "sweep", grid.string(), "--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Both ranks took runs.
  EXPECT_NE(r.out.find("[rank 0]: starting"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[rank 1]: starting"), std::string::npos) << r.out;
  for (const char* name : {"env=Hopper-v2_seed=0", "env=Hopper-v2_seed=1", "env=Walker2d-v2_seed=0",
                           "env=Walker2d-v2_seed=1"}) {
    const fs::path alone = dir / (std::string("alone_") + name);
    const auto a = RunProcess({BsacBinary(), "train", "--config",
                               (out / ".sweep" / (std::string(name) + ".toml")).string(), "--out",
                               alone.string(), "-q"});
    ASSERT_EQ(a.exit_code, 0) << a.err;
    const auto mine = FloatDatasets((alone / "checkpoints" / "checkpoint-1500.h5").string());
    ASSERT_FALSE(mine.empty());
    EXPECT_EQ(mine, FloatDatasets((out / name / "checkpoints" / "checkpoint-1500.h5").string())) << name;
  }
}

}  // namespace
}  // namespace bsac::engine
