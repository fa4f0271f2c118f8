#include "algo/critic.h"

#include <gtest/gtest.h>

#include "tests/algo/reference_nets.h"
#include "tests/support/numeric.h"

namespace bsac::algo {
namespace {

using bsac::testing::DoubleParams;
using bsac::testing::L1;
using bsac::testing::NormalisedError;
using bsac::testing::RandomFloats;
using bsac::testing::ReferenceCritic;

constexpr int kObs = 6, kAct = 3, kHidden = 16, kBatch = 4;

struct Fixture {
  Critic critic{kObs, kAct, kHidden};
  kernels::ParamArena arena;
  std::vector<float> obs = RandomFloats(kBatch * kObs, 1, -2, 2);
  std::vector<float> action = RandomFloats(kAct * kBatch, 2);  // [A x B]
  Fixture() {
    critic.Declare(arena, "critic/");
    arena.Allocate();
    critic.Bind(arena, "critic/");
    critic.Initialize(arena, 3);
  }
  std::vector<double> Obs(int b) const { return {obs.begin() + b * kObs, obs.begin() + (b + 1) * kObs}; }
  std::vector<double> Act(int b) const {
    std::vector<double> a(kAct);
    for (int j = 0; j < kAct; ++j) a[j] = action[j * kBatch + b];
    return a;
  }
};

TEST(Critic, ForwardMatchesPerSampleReference) {
  Fixture f;
  Critic::Workspace ws;
  f.critic.PrepareWorkspace(ws, kBatch);
  f.critic.Forward(f.arena.data(), f.obs.data(), f.action.data(), ws);
  const DoubleParams p(f.arena);
  for (int b = 0; b < kBatch; ++b) {
    double q[2];
    ReferenceCritic(p, kHidden, f.Obs(b), f.Act(b), q);
    EXPECT_NEAR(ws.q[b], q[0], 1e-5);
    EXPECT_NEAR(ws.q[kBatch + b], q[1], 1e-5);
  }
  EXPECT_NE(ws.q[0], ws.q[kBatch]);  // two different critics
}

// The critic loss sum_i mean (Q_i - y)^2: gradients of every parameter and of the action input.
TEST(Critic, BackwardMatchesFiniteDifferences) {
  Fixture f;
  const auto y = RandomFloats(kBatch, 4);
  Critic::Workspace ws;
  f.critic.PrepareWorkspace(ws, kBatch);
  f.critic.Forward(f.arena.data(), f.obs.data(), f.action.data(), ws);
  for (int g = 0; g < 2; ++g) {
    for (int b = 0; b < kBatch; ++b) ws.dq[g * kBatch + b] = 2 * (ws.q[g * kBatch + b] - y[b]) / kBatch;
  }
  f.arena.ZeroGrad();
  f.critic.Backward(f.arena.data(), f.arena.grad(), f.obs.data(), f.action.data(), true, ws);

  DoubleParams p(f.arena);
  std::vector<std::vector<double>> actions(kBatch);
  for (int b = 0; b < kBatch; ++b) actions[b] = f.Act(b);
  auto loss = [&]() {
    double total = 0;
    for (int b = 0; b < kBatch; ++b) {
      double q[2];
      ReferenceCritic(p, kHidden, f.Obs(b), actions[b], q);
      total += ((q[0] - y[b]) * (q[0] - y[b]) + (q[1] - y[b]) * (q[1] - y[b])) / kBatch;
    }
    return total;
  };
  const double step = 1e-6;
  for (int t = 0; t < static_cast<int>(f.arena.views().size()); ++t) {
    const auto& view = f.arena.views()[t];
    std::vector<double> fd(view.size), analytic(view.size);
    for (int64_t j = 0; j < view.size; ++j) {
      const double saved = p.tensors[t][j];
      p.tensors[t][j] = saved + step;
      const double up = loss();
      p.tensors[t][j] = saved - step;
      const double down = loss();
      p.tensors[t][j] = saved;
      fd[j] = (up - down) / (2 * step);
      analytic[j] = f.arena.Grad(t)[j];
    }
    EXPECT_GT(L1(fd), 1e-4) << view.name;
    EXPECT_LT(NormalisedError(fd, analytic), 1e-6) << view.name;
  }
  std::vector<double> fd_a, analytic_a;
  for (int b = 0; b < kBatch; ++b) {
    for (int j = 0; j < kAct; ++j) {
      const double saved = actions[b][j];
      actions[b][j] = saved + step;
      const double up = loss();
      actions[b][j] = saved - step;
      const double down = loss();
      actions[b][j] = saved;
      fd_a.push_back((up - down) / (2 * step));
      analytic_a.push_back(ws.daction[j * kBatch + b]);
    }
  }
  EXPECT_GT(L1(fd_a), 1e-4);
  EXPECT_LT(NormalisedError(fd_a, analytic_a), 1e-6);

  // Without parameter gradients, the action gradient is the same.
  std::vector<float> daction = ws.daction;
  f.critic.Backward(f.arena.data(), nullptr, f.obs.data(), f.action.data(), true, ws);
  EXPECT_EQ(daction, ws.daction);
}

}  // namespace
}  // namespace bsac::algo
