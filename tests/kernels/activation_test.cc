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
    EXPECT_EQ(y[i], std::tanh(x[i]));
  }
}

}  // namespace
}  // namespace bsac::kernels
