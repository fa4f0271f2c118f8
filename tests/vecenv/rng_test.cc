#include "vecenv/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <stdexcept>

namespace bsac::vecenv {
namespace {

TEST(Rng, SplitMix64KnownValues) {
  // The first outputs of SplitMix64 seeded with 0 (Vigna's reference splitmix64.c).
  EXPECT_EQ(SplitMix64(0), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(SplitMix64(0x9E3779B97F4A7C15ULL), 0x6E789E6AA1B965F4ULL);
}

TEST(Rng, StreamsDependOnSeedAndStream) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t s = 0; s < 4; ++s) {
    for (std::uint64_t i = 0; i < 64; ++i) seeds.insert(StreamSeed(s, i));
  }
  EXPECT_EQ(seeds.size(), 4u * 64u);
  EXPECT_EQ(Rng::ForStream(3, 5), Rng::ForStream(3, 5));
  EXPECT_EQ(Rng::ForStream(3, 5).NextU64(), std::mt19937_64(StreamSeed(3, 5))());
}

TEST(Rng, UniformUsesTop53Bits) {
  Rng a(42);
  std::mt19937_64 b(42);
  for (int k = 0; k < 100; ++k) {
    const double u = a.Uniform();
    EXPECT_EQ(u, static_cast<double>(b() >> 11) * 0x1p-53);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
  Rng c(1);
  for (int k = 0; k < 1000; ++k) {
    const double x = c.Uniform(-0.005, 0.005);
    EXPECT_GE(x, -0.005);
    EXPECT_LT(x, 0.005);
  }
}

TEST(Rng, NormalHasUnitMoments) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int k = 0; k < n; ++k) {
    const double z = rng.Normal();
    ASSERT_TRUE(std::isfinite(z));
    sum += z;
    sum2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

TEST(Rng, StateRoundTrips) {
  Rng a(9);
  for (int k = 0; k < 10; ++k) a.NextU64();
  const std::string state = a.State();
  Rng b(0);
  b.SetState(state);
  EXPECT_EQ(a, b);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(a.Uniform(), b.Uniform());
}

TEST(Rng, RejectsBadState) {
  Rng a(1);
  const Rng before = a;
  EXPECT_THROW(a.SetState("not a state"), std::invalid_argument);
  EXPECT_THROW(a.SetState(Rng(2).State() + " 17"), std::invalid_argument);
  EXPECT_EQ(a, before) << "a rejected state leaves the generator unchanged";
}

}  // namespace
}  // namespace bsac::vecenv
