#include "kernels/loss.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/numeric.h"

namespace bsac::kernels {
namespace {

using bsac::testing::RandomFloats;

TEST(MseLoss, HandComputed) {
  const float pred[] = {1.0f, 2.0f, -1.0f}, target[] = {0.0f, 4.0f, -1.5f};
  float grad[3];
  // ((1)^2 + (-2)^2 + (0.5)^2) / 3 = 5.25 / 3; grad = 2 diff / 3.
  EXPECT_DOUBLE_EQ(MseLoss(grad, pred, target, 3), 5.25 / 3);
  EXPECT_FLOAT_EQ(grad[0], 2.0f / 3);
  EXPECT_FLOAT_EQ(grad[1], -4.0f / 3);
  EXPECT_FLOAT_EQ(grad[2], 1.0f / 3);
}

TEST(HuberLoss, HandComputed) {
  const float pred[] = {0.5f, 3.0f, -2.0f}, target[] = {0.0f, 0.0f, 0.0f};
  float grad[3];
  // delta 1: 0.125, 1 * (3 - 0.5) = 2.5, 1 * (2 - 0.5) = 1.5; mean 4.125 / 3.
  EXPECT_DOUBLE_EQ(HuberLoss(grad, pred, target, 3, 1.0f), 4.125 / 3);
  EXPECT_FLOAT_EQ(grad[0], 0.5f / 3);
  EXPECT_FLOAT_EQ(grad[1], 1.0f / 3);
  EXPECT_FLOAT_EQ(grad[2], -1.0f / 3);
}

TEST(MseLoss, KeepsRelativeAccuracyAtBatch4096) {
  const int n = 4096;
  const auto pred = RandomFloats(n, 1, 50, 51), target = RandomFloats(n, 2, -1, 1);
  double exact = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = double{pred[i]} - target[i];
    exact += d * d;
  }
  exact /= n;
  EXPECT_NEAR(MseLoss(nullptr, pred.data(), target.data(), n), exact, 1e-6 * exact);
}

TEST(MseLoss, GradientMatchesFiniteDifferences) {
  const int n = 9;
  const auto pred = RandomFloats(n, 3), target = RandomFloats(n, 4);
  std::vector<float> grad(n);
  MseLoss(grad.data(), pred.data(), target.data(), n, 0.5f);
  for (int i = 0; i < n; ++i) {
    const double h = 1e-3;
    auto f = [&](double p) {
      double s = 0;
      for (int j = 0; j < n; ++j) {
        const double d = (j == i ? p : pred[j]) - double{target[j]};
        s += d * d;
      }
      return 0.5 * s / n;
    };
    EXPECT_NEAR(grad[i], (f(pred[i] + h) - f(pred[i] - h)) / (2 * h), 1e-6);
  }
}

TEST(PolyakUpdate, MovesTargetByTau) {
  float target[] = {1.0f, -2.0f, 0.0f};
  const float source[] = {3.0f, 2.0f, 1.0f};
  PolyakUpdate(target, source, 3, 0.25f);
  EXPECT_FLOAT_EQ(target[0], 1.5f);
  EXPECT_FLOAT_EQ(target[1], -1.0f);
  EXPECT_FLOAT_EQ(target[2], 0.25f);
}

}  // namespace
}  // namespace bsac::kernels
