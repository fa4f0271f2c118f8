#include "kernels/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace bsac::kernels {
namespace {

// Known-answer vectors of Philox4x32-10 published with Random123 (kat_vectors).
TEST(Philox, MatchesRandom123KnownAnswers) {
  EXPECT_EQ(Philox4x32({0, 0, 0, 0}, {0, 0}),
            (std::array<uint32_t, 4>{0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}));
  EXPECT_EQ(Philox4x32({0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff},
                       {0xffffffff, 0xffffffff}),
            (std::array<uint32_t, 4>{0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}));
  EXPECT_EQ(Philox4x32({0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344},
                       {0xa4093822, 0x299f31d0}),
            (std::array<uint32_t, 4>{0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}));
}

TEST(FillNormal, ElementDependsOnlyOnItsIndex) {
  std::vector<float> whole(1000), first(400), rest(600);
  FillNormal(whole.data(), 1000, 7, 3);
  FillNormal(first.data(), 400, 7, 3, 0);
  FillNormal(rest.data(), 600, 7, 3, 400);
  for (int i = 0; i < 400; ++i) ASSERT_EQ(whole[i], first[i]) << i;
  for (int i = 0; i < 600; ++i) ASSERT_EQ(whole[400 + i], rest[i]) << i;

  RandomStream stream(7, 3);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(whole[i], static_cast<float>(stream.Normal())) << i;
  }
}

TEST(FillNormal, StreamsAndSeedsDiffer) {
  std::vector<float> a(64), b(64), c(64);
  FillNormal(a.data(), 64, 1, 0);
  FillNormal(b.data(), 64, 1, 1);
  FillNormal(c.data(), 64, 2, 0);
  int same_ab = 0, same_ac = 0;
  for (int i = 0; i < 64; ++i) {
    same_ab += a[i] == b[i];
    same_ac += a[i] == c[i];
  }
  EXPECT_EQ(same_ab, 0);
  EXPECT_EQ(same_ac, 0);
}

// Moments of 2e5 draws: mean 0 +- 5 sigma/sqrt(n), variance 1, kurtosis 3.
TEST(FillNormal, HasStandardNormalMoments) {
  constexpr int kN = 200000;
  std::vector<float> x(kN);
  FillNormal(x.data(), kN, 42, 0);
  double m1 = 0, m2 = 0, m4 = 0;
  for (float v : x) {
    m1 += v;
    m2 += double{v} * v;
    m4 += double{v} * v * v * v;
  }
  m1 /= kN;
  m2 /= kN;
  m4 /= kN;
  EXPECT_NEAR(m1, 0.0, 5.0 / std::sqrt(kN));
  EXPECT_NEAR(m2, 1.0, 5.0 * std::sqrt(2.0 / kN));
  EXPECT_NEAR(m4, 3.0, 5.0 * std::sqrt(96.0 / kN));
}

TEST(FillUniform, StaysInRangeWithUniformMoments) {
  constexpr int kN = 100000;
  std::vector<float> x(kN);
  FillUniform(x.data(), kN, -2.0f, 3.0f, 5, 9);
  double mean = 0;
  for (float v : x) {
    ASSERT_GE(v, -2.0f);
    ASSERT_LE(v, 3.0f);
    mean += v;
  }
  mean /= kN;
  // U(-2, 3): mean 0.5, std 5 / sqrt(12).
  EXPECT_NEAR(mean, 0.5, 5.0 * (5.0 / std::sqrt(12.0)) / std::sqrt(kN));
}

TEST(RandomStream, PositionIsItsWholeState) {
  RandomStream a(11, 2);
  for (int i = 0; i < 5; ++i) a.Uniform();
  RandomStream b(a.seed(), a.stream(), a.position());
  EXPECT_EQ(a.Normal(), b.Normal());
  EXPECT_EQ(a.position(), 6u);
}

}  // namespace
}  // namespace bsac::kernels
