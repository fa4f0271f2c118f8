#include "kernels/adam.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

#include "kernels/loss.h"

namespace bsac::kernels {
namespace {

// One parameter p = 1, lr 0.1, betas (0.9, 0.999), eps 1e-8, gradients 0.5, -0.25, 1.0.
// Step 1 by hand: m = 0.05, v = 2.5e-4; bias corrections 0.1 and 1e-3, so
// p = 1 - (0.1 / 0.1) * 0.05 / (sqrt(2.5e-4) / sqrt(1e-3) + 1e-8) = 1 - 0.05 / 0.50000001.
// Steps 2 and 3 continue the same recurrences (values from the formula in double).
TEST(Adam, ThreeHandComputedSteps) {
  Adam adam(1, AdamConfig{0.1, 0.9, 0.999, 1e-8, 0.0});
  float p = 1.0f;
  const float grads[] = {0.5f, -0.25f, 1.0f};
  const double expected_p[] = {1.0 - 0.05 / 0.50000001, 0.8733662987078463, 0.8075551396770898};
  const double expected_m[] = {0.05, 0.02, 0.118};
  const double expected_v[] = {2.5e-4, 3.1225e-4, 1.31193775e-3};
  for (int t = 0; t < 3; ++t) {
    float g = grads[t];
    adam.Step(&p, &g);
    EXPECT_NEAR(p, expected_p[t], 1e-7) << "step " << t + 1;
    EXPECT_NEAR(adam.first_moment()[0], expected_m[t], 1e-6 * expected_m[t]) << "step " << t + 1;
    EXPECT_NEAR(adam.second_moment()[0], expected_v[t], 1e-6 * expected_v[t]) << "step " << t + 1;
  }
  EXPECT_EQ(adam.step_count(), 3);
}

// Recorded with torch 1.13.1 (Debian's python3-torch): tests/reference/adam_example.py.
#include "tests/kernels/adam_example.inc"

TEST(Adam, MatchesTorchRecordedExample) {
  Adam adam(kTorchN, AdamConfig{kTorchLr, 0.9, 0.999, 1e-8, 0.0});
  std::vector<float> p(kTorchInitial, kTorchInitial + kTorchN);
  for (int t = 0; t < kTorchSteps; ++t) {
    std::vector<float> g(kTorchGrads[t], kTorchGrads[t] + kTorchN);
    adam.Step(p.data(), g.data());
  }
  for (int i = 0; i < kTorchN; ++i) {
    // Same float operations in the same order as torch's single-tensor Adam.
    EXPECT_NEAR(p[i], kTorchFinal[i], 2e-7 * (1 + std::abs(kTorchFinal[i]))) << i;
  }
}

TEST(Adam, ClipsTheGlobalGradientNorm) {
  Adam adam(2, AdamConfig{0.1, 0.9, 0.999, 1e-8, 1.0});
  float p[] = {0.0f, 0.0f}, g[] = {3.0f, 4.0f};
  EXPECT_DOUBLE_EQ(adam.Step(p, g), 5.0);
  // Scaled by 1 / (5 + 1e-6), as torch.nn.utils.clip_grad_norm_.
  EXPECT_NEAR(g[0], 0.6f, 1e-6);
  EXPECT_NEAR(g[1], 0.8f, 1e-6);
  float q[] = {0.0f}, small[] = {0.5f};
  Adam unclipped(1, AdamConfig{0.1, 0.9, 0.999, 1e-8, 1.0});
  unclipped.Step(q, small);
  EXPECT_EQ(small[0], 0.5f);
}

}  // namespace
}  // namespace bsac::kernels

namespace bsac::kernels {
namespace {

// A step run through a range runner (as the learner spreads it over threads) equals the
// serial step bit for bit, whatever the split; every element is updated exactly once.
TEST(Adam, RangeRunnerGivesTheSerialResult) {
  const int64_t n = 1000;
  std::vector<float> p1(n), g(n);
  for (int64_t i = 0; i < n; ++i) {
    p1[i] = std::sin(0.1f * i);
    g[i] = std::cos(0.37f * i);
  }
  auto p2 = p1;
  Adam serial(n, AdamConfig{1e-2}), split(n, AdamConfig{1e-2});
  int calls = 0;
  const Adam::RangeRunner runner = [&](int64_t size, const std::function<void(int64_t, int64_t)>& fn) {
    for (int64_t b = size; b > 0; b -= 97) fn(std::max<int64_t>(0, b - 97), b);  // backwards
    ++calls;
  };
  for (int s = 0; s < 3; ++s) {
    serial.Step(p1.data(), g.data());
    split.Step(p2.data(), g.data(), runner);
  }
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(p1, p2);
  EXPECT_EQ(serial.first_moment(), split.first_moment());
  EXPECT_EQ(serial.second_moment(), split.second_moment());
  EXPECT_NE(p1[5], std::sin(0.5f));  // the parameters moved
}

// The fused step on shard gradients equals summing them in order, Step and PolyakUpdate one
// after the other, bit for bit, with and without clipping, whatever the split (n is not a
// multiple of the fused pass's block); the parts come back zeroed and grad holds their sum.
// Without clipping, a step with no gradient buffer and the parts kept is the same step.
TEST(Adam, StepSumEqualsSumThenStepThenPolyak) {
  const int64_t n = 5000;
  const float tau = 0.005f;
  for (const double clip : {0.0, 0.5}) {
    std::vector<float> p1(n), t1(n);
    for (int64_t i = 0; i < n; ++i) {
      p1[i] = std::sin(0.1f * i);
      t1[i] = std::cos(0.2f * i);
    }
    auto p2 = p1, t2 = t1, p3 = p1, t3 = t1;
    Adam separate(n, AdamConfig{1e-2, 0.9, 0.999, 1e-8, clip});
    Adam no_buffer(n, AdamConfig{1e-2, 0.9, 0.999, 1e-8, clip});
    Adam fused(n, AdamConfig{1e-2, 0.9, 0.999, 1e-8, clip});
    const Adam::RangeRunner runner = [](int64_t size,
                                        const std::function<void(int64_t, int64_t)>& fn) {
      for (int64_t b = 0; b < size; b += 1237) fn(b, std::min<int64_t>(size, b + 1237));
    };
    for (int step = 0; step < 3; ++step) {
      std::vector<std::vector<float>> parts(3, std::vector<float>(n));
      for (int k = 0; k < 3; ++k) {
        for (int64_t i = 0; i < n; ++i) parts[k][i] = std::cos(0.37f * i + k + step) / (k + 1);
      }
      std::vector<float> sum(n);
      for (int64_t i = 0; i < n; ++i) sum[i] = parts[0][i] + parts[1][i] + parts[2][i];
      const double norm = separate.Step(p1.data(), sum.data());
      PolyakUpdate(t1.data(), p1.data(), n, tau);

      // Without a gradient buffer (no clipping) and with the parts kept: the same step on a
      // copy, the parts left as they were.
      if (clip == 0.0) {
        const auto kept = parts;
        float* ptrs[] = {parts[0].data(), parts[1].data(), parts[2].data()};
        EXPECT_EQ(no_buffer.StepSum(p3.data(), nullptr, ptrs, 3, t3.data(), tau, runner, false),
                  0.0);
        EXPECT_EQ(parts, kept);
      }
      std::vector<float> grad(n, 7.0f);
      float* ptrs[] = {parts[0].data(), parts[1].data(), parts[2].data()};
      EXPECT_EQ(fused.StepSum(p2.data(), grad.data(), ptrs, 3, t2.data(), tau, runner), norm);
      EXPECT_EQ(grad, sum) << "clip " << clip;  // the (clipped) sum, as Step leaves it
      for (const auto& part : parts) EXPECT_EQ(part, std::vector<float>(n, 0.0f));
    }
    EXPECT_EQ(p1, p2) << "clip " << clip;
    EXPECT_EQ(t1, t2) << "clip " << clip;
    if (clip == 0.0) {
      EXPECT_EQ(p1, p3);
      EXPECT_EQ(t1, t3);
      EXPECT_EQ(separate.second_moment(), no_buffer.second_moment());
    } else {
      float* none[] = {nullptr};
      EXPECT_THROW(fused.StepSum(p2.data(), nullptr, none, 0, nullptr, tau), std::invalid_argument);
    }
    EXPECT_EQ(separate.first_moment(), fused.first_moment());
    EXPECT_EQ(separate.second_moment(), fused.second_moment());
    EXPECT_EQ(fused.step_count(), 3);
    EXPECT_NE(t2[5], std::cos(1.0f));  // the targets moved
  }
}

}  // namespace
}  // namespace bsac::kernels
