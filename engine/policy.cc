#include "engine/policy.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "algo/registry.h"
#include "engine/checkpoint.h"
#include "engine/config.h"
#include "vecenv/pool.h"

namespace bsac::engine {
namespace {

constexpr uint64_t kEvalSeedMix = 0x9e3779b97f4a7c15ull;

}  // namespace

ActionBounds::ActionBounds(const vecenv::TaskSpec& spec) {
  for (int a = 0; a < spec.action_size; ++a) {
    center.push_back(static_cast<float>((spec.action_high[a] + spec.action_low[a]) / 2));
    half.push_back(static_cast<float>((spec.action_high[a] - spec.action_low[a]) / 2));
  }
}

void ActionBounds::ToEnv(const float* action, float* env_action, size_t count) const {
  const size_t a = center.size();
  for (size_t i = 0; i < count; ++i) env_action[i] = center[i % a] + half[i % a] * action[i];
}

EvalResult EvaluatePolicy(algo::Learner& learner, const std::string& task, int episodes,
                          int threads, uint64_t pool_seed) {
  EvalResult r;
  if (episodes <= 0) return r;
  vecenv::Pool eval({task, episodes, threads, 0, pool_seed});
  const ActionBounds bounds(eval.spec());
  eval.Reset();
  const int a = eval.spec().action_size;
  std::vector<float> act(size_t(episodes) * a), env_act(act.size());
  std::vector<uint8_t> done(episodes, 0);
  r.returns.assign(episodes, 0.0);
  r.lengths.assign(episodes, 0.0);
  int remaining = episodes;
  while (remaining > 0) {
    learner.Act(eval.obs().data(), episodes, /*deterministic=*/true, 0, act.data());
    bounds.ToEnv(act.data(), env_act.data(), act.size());
    eval.Step(env_act);
    for (int i = 0; i < episodes; ++i) {
      if (!done[i] && (eval.terminated()[i] || eval.truncated()[i])) {
        done[i] = 1;
        --remaining;
        r.returns[i] = eval.episode_return()[i];
        r.lengths[i] = eval.episode_length()[i];
      }
    }
  }
  r.min = r.max = r.returns[0];
  for (int i = 0; i < episodes; ++i) {
    r.mean += r.returns[i] / episodes;
    r.mean_length += r.lengths[i] / episodes;
    r.min = std::min(r.min, r.returns[i]);
    r.max = std::max(r.max, r.returns[i]);
  }
  for (double v : r.returns) r.std += (v - r.mean) * (v - r.mean) / episodes;
  r.std = std::sqrt(r.std);
  return r;
}

uint64_t EvalPoolSeed(uint64_t seed, int64_t eval_index) {
  return seed ^ (kEvalSeedMix * static_cast<uint64_t>(eval_index + 1));
}

LoadedPolicy LoadPolicy(const std::string& checkpoint, const std::string& task, uint64_t seed,
                        int threads) {
  const CheckpointInfo info = ReadCheckpointInfo(checkpoint);
  RunConfig config(info.algorithm);
  ApplyToml(info.config_toml, checkpoint + ":/config", config);
  LoadedPolicy out;
  out.task = task.empty() ? info.task_id : task;
  const vecenv::TaskSpec spec = vecenv::GetTaskSpec(out.task);  // throws for an unknown task
  if (spec.obs_size != info.obs_size || spec.action_size != info.action_size) {
    throw std::invalid_argument(fmt::format(
        "{} was made for {} ({} observations, {} actions); {} has {} observations and {} "
        "actions",
        checkpoint, info.task_id, info.obs_size, info.action_size, out.task, spec.obs_size,
        spec.action_size));
  }
  algo::LearnerContext ctx;
  ctx.obs_size = spec.obs_size;
  ctx.action_size = spec.action_size;
  ctx.action_scale = ActionBounds(spec).half;
  ctx.num_envs = 0;  // acting only
  config.threads = threads;
  ctx.threads = config.ResolvedThreads();
  ctx.seed = seed;
  ctx.structure_toml = info.bsn_toml;
  out.learner = algo::FindAlgorithm(info.algorithm).create(config.learner(), ctx);
  LoadCheckpoint(checkpoint, *out.learner, nullptr, task.empty() ? info.task_id : "");
  return out;
}

EvalResult EvaluateCheckpoint(const std::string& checkpoint, int episodes, const std::string& task,
                              uint64_t seed, int threads) {
  if (episodes < 1) {
    throw std::invalid_argument("eval: --episodes must be at least 1, got " +
                                std::to_string(episodes));
  }
  LoadedPolicy p = LoadPolicy(checkpoint, task, seed, threads);
  EngineSettings pool;
  pool.threads = threads;
  return EvaluatePolicy(*p.learner, p.task, episodes, ResolvedThreads(pool), EvalPoolSeed(seed, 0));
}

}  // namespace bsac::engine
