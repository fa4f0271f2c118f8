#include "kernels/tanh_gaussian.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "tests/support/numeric.h"

namespace bsac::kernels {
namespace {

using bsac::testing::CentralDifferences;
using bsac::testing::L1;
using bsac::testing::NormalisedError;
using bsac::testing::RandomFloats;
using bsac::testing::ToDouble;

constexpr int kA = 3, kB = 5;

// A tail of 5 samples alone, then whole vectors of 16 and a tail with |u| up to ~20 and both
// log-std clamps reached.
TEST(TanhGaussian, ForwardMatchesDoubleReference) {
  struct Case {
    int a, batch;
    float mean, log_lo, log_hi;
    uint64_t seed;
  };
  for (const Case& c : {Case{kA, kB, 2, -3, 1, 1}, Case{4, 37, 12, -22, 3, 11}}) {
    const int n = c.a * c.batch;
    const auto mean = RandomFloats(n, c.seed, -c.mean, c.mean),
               log_std = RandomFloats(n, c.seed + 1, c.log_lo, c.log_hi),
               noise = RandomFloats(n, c.seed + 2, -2, 2);
    std::vector<float> act(n), pre(n), logp(c.batch);
    TanhGaussianForward(act.data(), pre.data(), logp.data(), mean.data(), log_std.data(),
                        noise.data(), c.a, c.batch);
    std::vector<double> act_ref(n), logp_ref(c.batch);
    const auto md = ToDouble(mean), ld = ToDouble(log_std), nd = ToDouble(noise);
    TanhGaussianForwardReference(act_ref.data(), logp_ref.data(), md.data(), ld.data(),
                                 nd.data(), c.a, c.batch);
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(act[i], act_ref[i], 1e-6 * std::max(1e-3, std::abs(act_ref[i]))) << i;
      const double l = std::clamp(ld[i], -20.0, 2.0);
      EXPECT_NEAR(pre[i], md[i] + std::exp(l) * nd[i], 1e-5 * (1 + std::abs(pre[i]))) << i;
    }
    for (int b = 0; b < c.batch; ++b) {
      ASSERT_TRUE(std::isfinite(logp[b]));
      EXPECT_NEAR(logp[b], logp_ref[b], 1e-5 * (1 + std::abs(logp_ref[b]))) << b;
    }
  }
}

TEST(TanhGaussian, LogProbIsFiniteAndAccurateForLargeU) {
  // One dimension, u = mean (noise 0 with log-std at the lower clamp), |u| up to 20.
  for (float u : {-20.0f, -15.0f, -9.0f, 0.0f, 9.0f, 15.0f, 20.0f}) {
    const float log_std = -20.0f, noise = 0.0f;
    float act, pre, logp;
    TanhGaussianForward(&act, &pre, &logp, &u, &log_std, &noise, 1, 1);
    // log p = -l - log(2 pi)/2 - log(1 - tanh^2 u), log(1 - tanh^2 u) = log(4) - 2|u| -
    // 2 log(1 + e^{-2|u|}), in double.
    const double du = std::abs(double{u});
    const double expected = 20.0 - 0.5 * std::log(2 * M_PI) -
                            (std::log(4.0) - 2 * du - 2 * std::log1p(std::exp(-2 * du)));
    ASSERT_TRUE(std::isfinite(logp)) << u;
    EXPECT_NEAR(logp, expected, 1e-5 * std::abs(expected)) << u;
  }
}

TEST(TanhGaussian, DeterministicModeIsTanhOfMean) {
  const auto mean = RandomFloats(kA * kB, 4, -3, 3), log_std = RandomFloats(kA * kB, 5);
  std::vector<float> act(kA * kB), pre(kA * kB);
  TanhGaussianForward(act.data(), pre.data(), nullptr, mean.data(), log_std.data(), nullptr, kA,
                      kB);
  for (int i = 0; i < kA * kB; ++i) {
    EXPECT_EQ(act[i], std::tanh(mean[i]));
    EXPECT_EQ(pre[i], mean[i]);
  }
}

TEST(TanhGaussian, BackwardMatchesFiniteDifferences) {
  const auto mean = RandomFloats(kA * kB, 6, -1.5, 1.5), log_std = RandomFloats(kA * kB, 7, -2, 1),
             noise = RandomFloats(kA * kB, 8, -2, 2), ca = RandomFloats(kA * kB, 9),
             cl = RandomFloats(kB, 10);
  const auto nd = ToDouble(noise);
  // loss = sum(ca * action) + sum(cl * log_prob), in double.
  auto loss = [&](const std::vector<double>& m, const std::vector<double>& l) {
    std::vector<double> act(kA * kB), logp(kB);
    TanhGaussianForwardReference(act.data(), logp.data(), m.data(), l.data(), nd.data(), kA, kB);
    double s = 0;
    for (int i = 0; i < kA * kB; ++i) s += ca[i] * act[i];
    for (int b = 0; b < kB; ++b) s += cl[b] * logp[b];
    return s;
  };
  std::vector<float> act(kA * kB), pre(kA * kB), logp(kB), dm(kA * kB), dl(kA * kB);
  TanhGaussianForward(act.data(), pre.data(), logp.data(), mean.data(), log_std.data(),
                      noise.data(), kA, kB);
  TanhGaussianBackward(dm.data(), dl.data(), ca.data(), cl.data(), act.data(), log_std.data(),
                       noise.data(), kA, kB);
  const auto md = ToDouble(mean), ld = ToDouble(log_std);
  const auto fd_m = CentralDifferences([&](const auto& v) { return loss(v, ld); }, md);
  const auto fd_l = CentralDifferences([&](const auto& v) { return loss(md, v); }, ld);
  EXPECT_GT(L1(fd_m), 0.1);
  EXPECT_GT(L1(fd_l), 0.1);
  EXPECT_LT(NormalisedError(fd_m, ToDouble(dm)), 1e-9);
  EXPECT_LT(NormalisedError(fd_l, ToDouble(dl)), 1e-9);
}

TEST(TanhGaussian, ClampStopsLogStdGradient) {
  const float mean = 0.3f, noise = 0.7f, da = 1.0f, dlp = 1.0f;
  for (float log_std : {-25.0f, 3.0f}) {
    float act, pre, logp, dm, dl;
    TanhGaussianForward(&act, &pre, &logp, &mean, &log_std, &noise, 1, 1);
    TanhGaussianBackward(&dm, &dl, &da, &dlp, &act, &log_std, &noise, 1, 1);
    EXPECT_EQ(dl, 0.0f) << log_std;
    EXPECT_NE(dm, 0.0f);
  }
}

}  // namespace
}  // namespace bsac::kernels
