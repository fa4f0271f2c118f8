#include "algo/actor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <utility>

#include "algo/critic.h"
#include "kernels/dense.h"
#include "tests/algo/reference_nets.h"
#include "tests/support/numeric.h"

namespace bsac::algo {
namespace {

using bsac::testing::DoubleParams;
using bsac::testing::L1;
using bsac::testing::NormalisedError;
using bsac::testing::RandomFloats;
using bsac::testing::ReferenceActor;

struct Fixture {
  DagActor actor;
  kernels::ParamArena arena;
  int batch;
  std::vector<float> obs, noise_seg;    // [B x O], [A x B] segments
  std::vector<double> noise_env;        // [B][A] in env order
  Fixture(const std::string& preset, int action_size, int obs_size, int batch_size,
          int hidden = 16)
      : Fixture(MakeBsnPreset(preset, action_size), obs_size, batch_size, hidden) {}
  Fixture(BsnSpec spec, int obs_size, int batch_size, int hidden)
      : actor(spec, obs_size, std::vector<float>(spec.action_size(), 1.0f),
              ActorConfig{hidden, {}}),
        batch(batch_size) {
    const int action_size = spec.action_size();
    actor.Declare(arena, "actor/");
    arena.Allocate();
    actor.Bind(arena, "actor/");
    actor.Initialize(arena, 7);
    obs = RandomFloats(int64_t{batch} * obs_size, 1, -2, 2);
    noise_seg = RandomFloats(int64_t{action_size} * batch, 2, -1.5, 1.5);
    noise_env.assign(size_t(batch) * action_size, 0.0);
    for (int i = 0; i < actor.spec().num_nodes(); ++i) {
      const auto& acts = actor.spec().node(i).actions;
      for (size_t j = 0; j < acts.size(); ++j) {
        for (int b = 0; b < batch; ++b) {
          noise_env[b * action_size + acts[j]] = noise_seg[(actor.seg_row(i) + j) * batch + b];
        }
      }
    }
  }
  std::vector<double> ObsRow(int b) const {
    const int o = actor.obs_size();
    return {obs.begin() + b * o, obs.begin() + (b + 1) * o};
  }
  std::vector<double> NoiseRow(int b) const {
    const int a = actor.action_size();
    return {noise_env.begin() + b * a, noise_env.begin() + (b + 1) * a};
  }
};

class ActorPresets : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(ActorPresets, ForwardMatchesPerSampleReference) {
  const auto [preset, action_size] = GetParam();
  Fixture f(preset, action_size, 9, 5);
  DagActor::Workspace ws;
  f.actor.PrepareWorkspace(ws, f.batch);
  f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws);
  const DoubleParams p(f.arena);
  for (int b = 0; b < f.batch; ++b) {
    std::vector<double> act, logp;
    ReferenceActor(f.actor, p, f.ObsRow(b), f.NoiseRow(b), act, logp);
    for (int a = 0; a < action_size; ++a) EXPECT_NEAR(ws.action[a * f.batch + b], act[a], 1e-5);
    for (int i = 0; i < f.actor.spec().num_nodes(); ++i) {
      const float got = ws.node_log_prob[f.actor.eval_position(i) * f.batch + b];
      EXPECT_NEAR(got, logp[i], 1e-4 * (1 + std::abs(logp[i]))) << "node " << i;
    }
  }
}

// The full actor objective, a random linear function of every action and every node's log-prob,
// differentiated with respect to every parameter of every node, against central differences of
// the double-precision reference.
TEST_P(ActorPresets, BackwardMatchesFiniteDifferencesForEveryParameter) {
  const auto [preset, action_size] = GetParam();
  Fixture f(preset, action_size, 7, 3);
  const int m = f.actor.spec().num_nodes();
  const auto ca = RandomFloats(int64_t{action_size} * f.batch, 3);  // [A x B] env order
  const auto cl = RandomFloats(int64_t{m} * f.batch, 4);            // [m x B] eval order
  DagActor::Workspace ws;
  f.actor.PrepareWorkspace(ws, f.batch);
  f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws);
  f.arena.ZeroGrad();
  f.actor.Backward(f.arena.data(), f.arena.grad(), f.obs.data(), f.noise_seg.data(), ca.data(),
                   cl.data(), ws);

  DoubleParams p(f.arena);
  auto objective = [&]() {
    double total = 0;
    for (int b = 0; b < f.batch; ++b) {
      std::vector<double> act, logp;
      ReferenceActor(f.actor, p, f.ObsRow(b), f.NoiseRow(b), act, logp);
      for (int a = 0; a < action_size; ++a) total += ca[a * f.batch + b] * act[a];
      for (int i = 0; i < m; ++i) total += cl[f.actor.eval_position(i) * f.batch + b] * logp[i];
    }
    return total;
  };
  for (int t = 0; t < static_cast<int>(f.arena.views().size()); ++t) {
    const auto& view = f.arena.views()[t];
    std::vector<double> fd(view.size), analytic(view.size);
    for (int64_t j = 0; j < view.size; ++j) {
      const double saved = p.tensors[t][j], step = 1e-6;
      p.tensors[t][j] = saved + step;
      const double up = objective();
      p.tensors[t][j] = saved - step;
      const double down = objective();
      p.tensors[t][j] = saved;
      fd[j] = (up - down) / (2 * step);
      analytic[j] = f.arena.Grad(t)[j];
    }
    EXPECT_GT(L1(fd), 1e-3) << view.name << ": the gradient is zero, the check proves nothing";
    EXPECT_LT(NormalisedError(fd, analytic), 1e-6) << view.name;
  }
}

// Every tensor, and every node's rows of the fused state projection, draws its initial values
// from numbers of its own, and none shares them with the critics of the same seed: equal draws
// scaled by two bounds give the same ratios w[i] / w[0].
TEST_P(ActorPresets, InitialTensorsDrawNumbersOfTheirOwn) {
  const auto [preset, action_size] = GetParam();
  const int obs_size = 7, hidden = 16;
  Fixture f(preset, action_size, obs_size, 1, hidden);
  Critic critic(obs_size, action_size, hidden);
  kernels::ParamArena critic_arena;
  critic.Declare(critic_arena, "critic/");
  critic_arena.Allocate();
  critic.Bind(critic_arena, "critic/");
  critic.Initialize(critic_arena, 7);

  struct Block {
    std::string name;
    const float* w;
    int64_t size;
  };
  std::vector<Block> blocks;
  const int m = f.actor.spec().num_nodes();
  for (size_t t = 0; t < f.arena.views().size(); ++t) {
    const auto& view = f.arena.views()[t];
    const float* w = f.arena.data() + view.offset;
    const bool fused = view.name.find("state_projection/") != std::string::npos;
    const int64_t per_node = view.size / m;
    for (int k = 0; k < (fused ? m : 1); ++k) {
      blocks.push_back({view.name + (fused ? " node " + std::to_string(k) : ""), w + k * per_node,
                        fused ? per_node : view.size});
    }
  }
  for (const auto& view : critic_arena.views()) {
    blocks.push_back({view.name, critic_arena.data() + view.offset, view.size});
  }
  constexpr int kCompared = 8;  // blocks with fewer elements (heads' biases) are left out
  std::erase_if(blocks, [](const Block& b) { return b.size < kCompared; });
  for (size_t i = 0; i < blocks.size(); ++i) {
    for (size_t j = i + 1; j < blocks.size(); ++j) {
      int same = 0;
      for (int e = 1; e < kCompared; ++e) {
        const double ri = double{blocks[i].w[e]} / blocks[i].w[0];
        const double rj = double{blocks[j].w[e]} / blocks[j].w[0];
        same += std::abs(ri - rj) <= 1e-4 * std::max(1.0, std::abs(ri));
      }
      EXPECT_LT(same, kCompared - 1) << blocks[i].name << " and " << blocks[j].name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Presets, ActorPresets,
                         ::testing::Values(std::make_tuple("hopper-3p", 3),
                                           std::make_tuple("walker2d-5p", 6),
                                           std::make_tuple("humanoid-5p", 17),
                                           std::make_tuple("humanoid-9p", 17),
                                           std::make_tuple("sac", 4)));

// At batch 1 the column copies of the few-input weights (the state projection below 64 inputs,
// the parents' parts) give the per-sample reference's actions and log-probs; from 64 inputs the
// projection stays row-major and only the parents' parts use them.
TEST_P(ActorPresets, ForwardWithColumnsMatchesPerSampleReference) {
  const auto [preset, action_size] = GetParam();
  for (const int obs_size : {11, 17, 70}) {
    SCOPED_TRACE(::testing::Message() << "obs " << obs_size);
    Fixture f(preset, action_size, obs_size, 1, 32);
    DagActor::Columns columns;
    f.actor.PrepareColumns(f.arena.data(), columns);
    EXPECT_EQ(columns.state.empty(), obs_size >= kernels::kColumnsLeadBelow);
    DagActor::Workspace ws;
    f.actor.PrepareWorkspace(ws, 1);
    f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws, &columns);
    const DoubleParams p(f.arena);
    std::vector<double> act, logp;
    ReferenceActor(f.actor, p, f.ObsRow(0), f.NoiseRow(0), act, logp);
    for (int a = 0; a < action_size; ++a) EXPECT_NEAR(ws.action[a], act[a], 1e-5) << "action " << a;
    for (int i = 0; i < f.actor.spec().num_nodes(); ++i) {
      const float got = ws.node_log_prob[f.actor.eval_position(i)];
      EXPECT_NEAR(got, logp[i], 1e-4 * (1 + std::abs(logp[i]))) << "node " << i;
    }
    // The forward reads the copies, not the parameters: changed copies change the action
    // (SAC with 70 inputs has none to read).
    const kernels::AlignedFloats action = ws.action;
    for (float& v : columns.state) v = -v;
    for (float& v : columns.parents) v = -v;
    f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws, &columns);
    const bool none = columns.state.empty() && f.actor.spec().num_nodes() == 1;
    EXPECT_EQ(ws.action == action, none);
  }
}

// Without log-probs (acting) a forward gives the same actions, sampled or deterministic, at batch
// 1 and above, split or not, and leaves node_log_prob as it was.
TEST_P(ActorPresets, ForwardWithoutLogProbsGivesTheSameActions) {
  const auto [preset, action_size] = GetParam();
  for (const int batch : {1, 5}) {
    Fixture f(preset, action_size, 11, batch, 32);
    const float* sampled = f.noise_seg.data();
    for (const float* noise : {static_cast<const float*>(nullptr), sampled}) {
      DagActor::Workspace with, without;
      f.actor.PrepareWorkspace(with, batch, 2);
      f.actor.PrepareWorkspace(without, batch, 2);
      without.log_probs = false;
      std::fill(without.node_log_prob.begin(), without.node_log_prob.end(), 7.0f);
      f.actor.Forward(f.arena.data(), f.obs.data(), noise, with);
      f.actor.Forward(f.arena.data(), f.obs.data(), noise, without);
      EXPECT_EQ(with.action, without.action) << "batch " << batch;
      for (float v : without.node_log_prob) ASSERT_EQ(v, 7.0f);
      const DagActor::TaskRunner reversed = [](int tasks, const std::function<void(int)>& fn) {
        for (int t = tasks - 1; t >= 0; --t) fn(t);
      };
      f.actor.ForwardSplit(f.arena.data(), f.obs.data(), noise, without, f.actor.PlanSplit(2),
                           reversed);
      EXPECT_EQ(with.action, without.action) << "split, batch " << batch;
      for (float v : without.node_log_prob) ASSERT_EQ(v, 7.0f);
    }
  }
}

// ActColumns makes the copies again after any write through the arena, and only then.
TEST(ActColumns, FollowTheArenaThroughWrites) {
  Fixture f("hopper-3p", 3, 11, 1, 16);
  const kernels::ParamArena& read = f.arena;
  ActColumns cache;
  const DagActor::Columns* columns = cache.Get(f.actor, read);
  DagActor::Columns fresh;
  f.actor.PrepareColumns(read.data(), fresh);
  EXPECT_EQ(columns->state, fresh.state);
  EXPECT_EQ(columns->parents, fresh.parents);
  // A write through data(): a changed state weight and parents' weight show in the next Get.
  const int w_state = read.Find("actor/state_projection/weight"),
            w_parent = read.Find("actor/knee/layer0_parents/weight");
  f.arena.data()[read.views()[w_state].offset + 1] = 0.5f;  // row 0, input 1
  f.arena.Param(w_parent)[2] = -0.25f;                        // row 2 of knee's parents
  columns = cache.Get(f.actor, read);
  f.actor.PrepareColumns(read.data(), fresh);
  EXPECT_EQ(columns->state, fresh.state);
  EXPECT_EQ(columns->parents, fresh.parents);
  EXPECT_EQ(columns->state[int64_t{1} * 3 * 16 + 0], 0.5f);  // input 1, row 0
  // Reading alone does not make them again: a write that bypasses the arena's accessors (which
  // its contract forbids) stays unseen, so Get kept the copies.
  float* raw = f.arena.data();
  const DagActor::Columns* before = cache.Get(f.actor, read);
  raw[read.views()[w_state].offset + 1] = 0.75f;
  EXPECT_EQ(cache.Get(f.actor, read)->state[int64_t{1} * 3 * 16], 0.5f);
  EXPECT_EQ(cache.Get(f.actor, read), before);
}

// ForwardSplit with 2 and 3 tasks, on threads and in reverse order, against Forward's `ws`
// (both with `columns`, which may be null).
void ExpectSplitEqualsForward(Fixture& f, const DagActor::Workspace& ws, const std::string& what,
                              const DagActor::Columns* columns = nullptr) {
  const DagActor::TaskRunner threads = [](int tasks, const std::function<void(int)>& fn) {
    std::vector<std::thread> pool;
    for (int t = 0; t < tasks; ++t) pool.emplace_back(fn, t);
    for (auto& th : pool) th.join();
  };
  const DagActor::TaskRunner reversed = [](int tasks, const std::function<void(int)>& fn) {
    for (int t = tasks - 1; t >= 0; --t) fn(t);
  };
  for (const int tasks : {2, 3}) {
    for (const auto* run : {&threads, &reversed}) {
      DagActor::Workspace split;
      f.actor.PrepareWorkspace(split, f.batch, tasks);
      f.actor.ForwardSplit(f.arena.data(), f.obs.data(), f.noise_seg.data(), split,
                           f.actor.PlanSplit(tasks), *run, columns);
      EXPECT_EQ(split.action, ws.action) << what << " tasks " << tasks;
      EXPECT_EQ(split.node_log_prob, ws.node_log_prob) << what << " tasks " << tasks;
      EXPECT_EQ(split.h1, ws.h1) << what << " tasks " << tasks;
      EXPECT_EQ(split.h0, ws.h0) << what << " tasks " << tasks;
      EXPECT_EQ(split.head, ws.head) << what << " tasks " << tasks;
      EXPECT_EQ(split.pre_tanh, ws.pre_tanh) << what << " tasks " << tasks;
    }
  }
}

// ForwardSplit against Forward, bit for bit, whichever thread runs which list: tasks on their own
// threads, and tasks run one after the other in reverse order (a worker that starts late finds
// its lists done by the others). At batch 1 the one-node depths (hopper-3p's knee and ankle;
// with the 7-float observation, at most H / 4, also a single root) split their hidden rows,
// with 3 tasks unevenly (32 rows: 0, 16, 16), and every task runs their heads for itself.
TEST_P(ActorPresets, ForwardSplitEqualsForwardBitForBit) {
  const auto [preset, action_size] = GetParam();
  // (batch, observation, hidden): obs 7 <= 32 / 4 and 32 <= 128 / 4 are "lazy" (the latter
  // through the long-row product), 37 is not.
  for (const auto& [batch, obs_size, hidden] : {std::tuple{1, 37, 32}, std::tuple{1, 7, 32},
                                                 std::tuple{1, 32, 128}, std::tuple{3, 37, 32}}) {
    SCOPED_TRACE(::testing::Message() << "batch " << batch << " obs " << obs_size << " hidden "
                                      << hidden);
    Fixture f(preset, action_size, obs_size, batch, hidden);
    DagActor::Workspace ws;
    f.actor.PrepareWorkspace(ws, batch);
    f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws);
    ExpectSplitEqualsForward(f, ws, preset);
    // With the batch-1 column copies (ignored at batch 3).
    DagActor::Columns columns;
    f.actor.PrepareColumns(f.arena.data(), columns);
    f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws, &columns);
    ExpectSplitEqualsForward(f, ws, std::string(preset) + " with columns", &columns);
    DagActor::Workspace small;
    f.actor.PrepareWorkspace(small, batch, 1);
    const DagActor::TaskRunner reversed = [](int tasks, const std::function<void(int)>& fn) {
      for (int t = tasks - 1; t >= 0; --t) fn(t);
    };
    EXPECT_THROW(f.actor.ForwardSplit(f.arena.data(), f.obs.data(), nullptr, small,
                                      f.actor.PlanSplit(2), reversed),
                 std::logic_error);
  }
}

// A one-node depth after a wider one (a join of two branches): its tasks take the parents'
// actions from the workspace the wide depth filled, then split the join's rows.
TEST(Actor, ForwardSplitJoinAfterAWideDepthEqualsForward) {
  const BsnSpec diamond("diamond",
                        {{"root", {0}, {}},
                         {"left", {1, 2}, {"root"}},
                         {"right", {3}, {"root"}},
                         {"join", {4}, {"left", "right"}}},
                        5);
  for (const int obs_size : {7, 37}) {
    SCOPED_TRACE(::testing::Message() << "obs " << obs_size);
    Fixture f(diamond, obs_size, 1, 32);
    DagActor::Workspace ws;
    f.actor.PrepareWorkspace(ws, 1);
    f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws);
    ExpectSplitEqualsForward(f, ws, "diamond");
    DagActor::Columns columns;
    f.actor.PrepareColumns(f.arena.data(), columns);
    f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws, &columns);
    ExpectSplitEqualsForward(f, ws, "diamond with columns", &columns);
  }
}

// A chain longer than ForwardSplit's step arrays (64 one-node depths, 65 steps) runs Forward
// on the calling task instead, with the same result.
TEST(Actor, ForwardSplitOfAVeryLongChainEqualsForward) {
  std::vector<BsnNode> nodes;
  // (Names built with +=: GCC 12 warns falsely on "n" + std::to_string(i), -Wrestrict.)
  const auto name = [](int i) {
    std::string s = "n";
    s += std::to_string(i);
    return s;
  };
  for (int i = 0; i < 64; ++i) {
    std::vector<std::string> parents;
    if (i > 0) parents.push_back(name(i - 1));
    nodes.push_back({name(i), {i}, parents});
  }
  Fixture f(BsnSpec("chain", nodes, 64), 3, 1, 16);
  DagActor::Workspace ws;
  f.actor.PrepareWorkspace(ws, 1);
  f.actor.Forward(f.arena.data(), f.obs.data(), f.noise_seg.data(), ws);
  ExpectSplitEqualsForward(f, ws, "chain");
}

// Every projection row in phase 0 exactly once (16-row blocks), every node in its depth's phase
// exactly once, and the depth-0 nodes with their own projection rows.
TEST_P(ActorPresets, PlanSplitCoversEveryRowAndNodeOnce) {
  const auto [preset, action_size] = GetParam();
  Fixture f(preset, action_size, 37, 1, 32);
  const int m = f.actor.spec().num_nodes(), h = f.actor.hidden();
  for (const int tasks : {1, 2, 3, 8}) {
    const auto plan = f.actor.PlanSplit(tasks);
    ASSERT_EQ(plan.tasks, tasks);
    std::vector<int> row_hits(m * h, 0), node_hits(m, 0);
    for (int t = 0; t < tasks; ++t) {
      for (const auto& [r0, r1] : plan.rows[t]) {
        EXPECT_EQ(r0 % 16, 0);
        EXPECT_EQ(r1 % 16, 0);
        for (int r = r0; r < r1; ++r) ++row_hits[r];
      }
    }
    EXPECT_EQ(row_hits, std::vector<int>(m * h, 1)) << preset << " tasks " << tasks;
    for (size_t phase = 0; phase < plan.nodes.size(); ++phase) {
      for (int t = 0; t < tasks; ++t) {
        for (int k : plan.nodes[phase][t]) {
          ++node_hits[k];
          const int node = f.actor.spec().order()[k];
          EXPECT_EQ(f.actor.spec().depth(node), static_cast<int>(phase));
          if (phase == 0) {
            bool own_rows = false;
            for (const auto& [r0, r1] : plan.rows[t]) own_rows |= r0 <= k * h && (k + 1) * h <= r1;
            EXPECT_TRUE(own_rows) << preset << ": node " << k << " without its projection rows";
          }
        }
      }
    }
    EXPECT_EQ(node_hits, std::vector<int>(m, 1)) << preset << " tasks " << tasks;
  }
}

TEST(DagActor, DeterministicActionIsTanhOfMean) {
  Fixture f("walker2d-5p", 6, 5, 4);
  DagActor::Workspace ws;
  f.actor.PrepareWorkspace(ws, f.batch);
  f.actor.Forward(f.arena.data(), f.obs.data(), nullptr, ws);
  const DoubleParams p(f.arena);
  const std::vector<double> zero(6, 0.0);
  for (int b = 0; b < f.batch; ++b) {
    std::vector<double> act, logp;
    ReferenceActor(f.actor, p, f.ObsRow(b), zero, act, logp);
    for (int a = 0; a < 6; ++a) EXPECT_NEAR(ws.action[a * f.batch + b], act[a], 1e-5);
  }
}

TEST(DagActor, ActionScaleEntersTheLogProb) {
  const BsnSpec spec = MakeBsnPreset("sac", 2);
  DagActor unit(spec, 3, {1.0f, 1.0f}, ActorConfig{16, {}});
  DagActor scaled(spec, 3, {0.4f, 0.4f}, ActorConfig{16, {}});
  kernels::ParamArena arena;
  unit.Declare(arena, "actor/");
  arena.Allocate();
  unit.Bind(arena, "actor/");
  scaled.Bind(arena, "actor/");
  unit.Initialize(arena, 1);
  const auto obs = RandomFloats(3, 5);
  DagActor::Workspace a, b;
  unit.PrepareWorkspace(a, 1);
  scaled.PrepareWorkspace(b, 1);
  unit.Forward(arena.data(), obs.data(), nullptr, a);
  scaled.Forward(arena.data(), obs.data(), nullptr, b);
  EXPECT_NEAR(b.node_log_prob[0] - a.node_log_prob[0], -2 * std::log(0.4), 1e-5);
}

TEST(DagActor, RejectsBadWidthAndScales) {
  EXPECT_THROW(DagActor(MakeBsnPreset("sac", 2), 3, {1, 1}, ActorConfig{20, {}}),
               std::invalid_argument);
  EXPECT_THROW(DagActor(MakeBsnPreset("sac", 2), 3, {1}, ActorConfig{16, {}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace bsac::algo
