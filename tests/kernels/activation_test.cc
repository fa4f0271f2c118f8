#include "kernels/activation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/numeric.h"

namespace bsac::kernels {
namespace {

using bsac::testing::RandomFloats;

TEST(Relu, ForwardAndBackwardFollowTheDefinition) {
  const int n = 1000 + 3;  // not a multiple of the vector width
  const auto x = RandomFloats(n, 1), dy = RandomFloats(n, 2);
  std::vector<float> y(n), dx(n);
  ReluForward(y.data(), x.data(), n);
  ReluBackward(dx.data(), dy.data(), y.data(), n);
  int positive = 0;
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(y[i], x[i] > 0 ? x[i] : 0.0f);
    ASSERT_EQ(dx[i], x[i] > 0 ? dy[i] : 0.0f);
    positive += x[i] > 0;
  }
  EXPECT_GT(positive, n / 4);
  EXPECT_LT(positive, 3 * n / 4);
}

TEST(Tanh, BackwardMatchesFiniteDifferences) {
  const int n = 37;
  const auto x = RandomFloats(n, 3, -3, 3), dy = RandomFloats(n, 4);
  std::vector<float> y(n), dx(n);
  TanhForward(y.data(), x.data(), n);
  TanhBackward(dx.data(), dy.data(), y.data(), n);
  for (int i = 0; i < n; ++i) {
    const double h = 1e-5, xi = x[i];
    const double fd = dy[i] * (std::tanh(xi + h) - std::tanh(xi - h)) / (2 * h);
    EXPECT_NEAR(dx[i], fd, 1e-6 * (1 + std::abs(fd)));
  }
}

// The vectorised tanh against libm's in double, over a dense range, saturation and tiny values.
TEST(Tanh, ForwardIsWithinAFewUlps) {
  std::vector<float> x;
  for (int i = -40000; i <= 40000; ++i) x.push_back(i * 5e-4f);
  for (float v : {1e-30f, -1e-8f, 1e-4f, 9.5f, -12.0f, 30.0f, -88.0f}) x.push_back(v);
  std::vector<float> y(x.size());
  TanhForward(y.data(), x.data(), static_cast<int64_t>(x.size()));
  double worst = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double want = std::tanh(double{x[i]});
    worst = std::max(worst, std::abs(y[i] - want) / (1e-30 + std::abs(want)));
    EXPECT_LE(std::abs(y[i]), 1.0f);
  }
  EXPECT_LT(worst, 1e-6);  // float's epsilon is 1.2e-7: a few ulps
}

}  // namespace
}  // namespace bsac::kernels
