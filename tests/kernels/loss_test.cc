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

// Shards of a batch give the whole batch's loss and gradient.
TEST(SquaredErrorSum, ShardsAddUpToTheBatch) {
  const int n = 10;
  const auto pred = RandomFloats(n, 5), target = RandomFloats(n, 6);
  std::vector<float> whole(n), parts(n);
  const double mse = MseLoss(whole.data(), pred.data(), target.data(), n);
  double sum = SquaredErrorSum(parts.data(), pred.data(), target.data(), 4, 1.0f / n);
  sum = SquaredErrorSum(parts.data() + 4, pred.data() + 4, target.data() + 4, 6, 1.0f / n, sum);
  EXPECT_DOUBLE_EQ(sum / n, mse);
  for (int i = 0; i < n; ++i) {
    EXPECT_FLOAT_EQ(parts[i], whole[i]);
    EXPECT_FLOAT_EQ(parts[i], 2.0f * (pred[i] - target[i]) / n);  // by hand
  }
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
  MseLoss(grad.data(), pred.data(), target.data(), n);
  for (int i = 0; i < n; ++i) {
    const double h = 1e-3;
    auto f = [&](double p) {
      double s = 0;
      for (int j = 0; j < n; ++j) {
        const double d = (j == i ? p : pred[j]) - double{target[j]};
        s += d * d;
      }
      return s / n;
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
