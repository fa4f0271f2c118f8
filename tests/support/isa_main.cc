// The GoogleTest main of the kernel and learner tests: every test runs once per instruction set
// this CPU supports (kernels/isa.h), so that an AVX-512 machine also tests the AVX2 and portable
// copies. Iteration i of --gtest_repeat uses set i (modulo their number); by default the repeat
// count is their number. With BSAC_ISA set, that set alone.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

#include "kernels/isa.h"

namespace {

using bsac::kernels::Isa;

class IsaPerIteration : public ::testing::EmptyTestEventListener {
 public:
  explicit IsaPerIteration(std::vector<Isa> isas) : isas_(std::move(isas)) {}
  void OnTestIterationStart(const ::testing::UnitTest&, int iteration) override {
    const Isa isa = isas_[static_cast<size_t>(iteration) % isas_.size()];
    bsac::kernels::UseIsa(isa);
    std::printf("[ ISA      ] %s\n", bsac::kernels::IsaName(isa));
    std::fflush(stdout);
  }

 private:
  std::vector<Isa> isas_;
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  const char* forced = std::getenv("BSAC_ISA");
  const std::vector<Isa> isas = forced != nullptr && *forced != '\0'
                                    ? std::vector<Isa>{bsac::kernels::ActiveIsa()}
                                    : bsac::kernels::SupportedIsas();
  if (GTEST_FLAG_GET(repeat) == 1) GTEST_FLAG_SET(repeat, static_cast<int>(isas.size()));
  ::testing::UnitTest::GetInstance()->listeners().Append(new IsaPerIteration(isas));
  return RUN_ALL_TESTS();
}
