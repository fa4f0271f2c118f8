// The instruction set chosen at run time, through the real binary: BSAC_ISA forces each set the
// CPU supports (and `bsac --version` names it), and refuses an unknown name or a set the CPU
// lacks before anything runs.
#include <gtest/gtest.h>

#include <filesystem>

#include "kernels/isa.h"
#include "tests/support/files.h"
#include "tests/support/process.h"

namespace bsac::engine {
namespace {

namespace fs = std::filesystem;
using bsac::testing::BsacBinary;
using bsac::testing::FreshDir;
using bsac::testing::RunProcess;

TEST(Isa, EachSupportedSetTrainsAndNamesItself) {
  for (kernels::Isa isa : kernels::SupportedIsas()) {
    const std::string name = kernels::IsaName(isa);
    SCOPED_TRACE(name);
    const auto version = RunProcess({"/usr/bin/env", "BSAC_ISA=" + name, BsacBinary(), "--version"});
    ASSERT_EQ(version.exit_code, 0) << version.err;
    EXPECT_NE(version.out.find("kernels: " + name + " (this CPU: "), std::string::npos)
        << version.out;
    const fs::path out = FreshDir("isa_train_" + name);
    const auto r = RunProcess({"/usr/bin/env", "BSAC_ISA=" + name, BsacBinary(), "train", "--env",
                               "Hopper-v2", "--bsn", "hopper-3p", "--hidden", "32", "--batch", "32",
                               "--steps", "400", "--random-steps", "100", "--eval-every", "400",
                               "--eval-episodes", "1", "--threads", "2", "--out", out.string(), "-q"});
    EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
    EXPECT_TRUE(fs::exists(out / "checkpoints" / "checkpoint-400.h5"));
  }
}

TEST(Isa, RefusesUnknownAndMissingSets) {
  const auto unknown = RunProcess({"/usr/bin/env", "BSAC_ISA=sse9", BsacBinary(), "envs"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown instruction set 'sse9'; known: avx512, avx2, generic"),
            std::string::npos)
      << unknown.err;
  bool missing = false;
  for (kernels::Isa isa : {kernels::Isa::kAvx512, kernels::Isa::kAvx2}) {
    if (kernels::IsaSupported(isa)) continue;
    missing = true;
    const std::string name = kernels::IsaName(isa);
    const auto r = RunProcess({"/usr/bin/env", "BSAC_ISA=" + name, BsacBinary(), "envs"});
    EXPECT_EQ(r.exit_code, 2) << name;
    EXPECT_NE(r.err.find("BSAC_ISA=" + name + ": this CPU does not support it"), std::string::npos)
        << r.err;
  }
  if (!missing) GTEST_SKIP() << "this CPU supports every set; only the unknown name was refused";
}

}  // namespace
}  // namespace bsac::engine
