#include "engine/cli.h"

#include <gtest/gtest.h>

#include <sstream>

#include "tests/support/process.h"

namespace bsac::engine {
namespace {

using bsac::testing::BsacBinary;
using bsac::testing::RunProcess;

TEST(BsacProgram, VersionNamesEngineAndMujoco) {
  const auto r = RunProcess({BsacBinary(), "--version"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bsac 0."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MuJoCo 2.2.2"), std::string::npos) << r.out;
}

TEST(BsacProgram, HelpListsOptions) {
  const auto r = RunProcess({BsacBinary(), "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("--version"), std::string::npos) << r.out;
}

TEST(BsacProgram, UnknownOptionFails) {
  const auto r = RunProcess({BsacBinary(), "--no-such-flag"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no-such-flag"), std::string::npos) << r.err;
}

TEST(RunCli, RefusesMismatchedMujoco) {
  const char* argv[] = {"bsac", "--version"};
  std::ostringstream out, err;
  EXPECT_EQ(RunCli(2, argv, {222, 230}, out, err), 1);
  EXPECT_EQ(out.str(), "");
  EXPECT_NE(err.str().find("mismatch"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("2.3.0"), std::string::npos) << err.str();
}

TEST(RunCli, MatchingMujocoRuns) {
  const char* argv[] = {"bsac", "--version"};
  std::ostringstream out, err;
  EXPECT_EQ(RunCli(2, argv, {222, 222}, out, err), 0) << err.str();
  EXPECT_NE(out.str().find("MuJoCo 2.2.2"), std::string::npos);
}

}  // namespace
}  // namespace bsac::engine
