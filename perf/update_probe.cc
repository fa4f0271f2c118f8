#include "perf/update_probe.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <vector>

#include "algo/bsac.h"
#include "algo/td3.h"
#include "kernels/fma_peak.h"
#include "kernels/rng.h"
#include "vecenv/registry.h"

namespace bsac::perf {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

struct UpdateProbe::Impl {
  std::unique_ptr<algo::BsacLearner> learner;
  std::unique_ptr<algo::Td3Learner> td3;  // variant td3 or ddpg
  algo::ReplayBatch batch;
  uint64_t index = 0;
  int batch_size = 0;
};

UpdateProbe::UpdateProbe(const std::string& preset, int obs_size, int action_size, int batch,
                         int threads, const std::string& variant, int shard_size)
    : impl_(std::make_unique<Impl>()) {
  impl_->batch_size = batch;
  if (variant == "td3" || variant == "ddpg") {
    algo::Td3Config config = variant == "ddpg" ? algo::DdpgDefaults() : algo::Td3Config{};
    config.seed = 1;
    config.shard_size = shard_size;
    impl_->td3 = std::make_unique<algo::Td3Learner>(algo::MakeBsnPreset(preset, action_size),
                                                    obs_size, std::vector<float>(action_size, 1.0f),
                                                    config, threads);
  } else {
    algo::BsacConfig config;
    config.seed = 1;
    config.variant = algo::ParseVariant(variant);
    config.shard_size = shard_size;
    impl_->learner = std::make_unique<algo::BsacLearner>(
        algo::MakeBsnPreset(preset, action_size), obs_size, std::vector<float>(action_size, 1.0f),
        config, threads);
  }
  algo::ReplayBuffer replay(4096, obs_size, action_size, 1);
  std::vector<float> obs(obs_size), next(obs_size), act(action_size);
  for (int i = 0; i < 4096; ++i) {
    kernels::FillUniform(obs.data(), obs_size, -1, 1, 7, i);
    kernels::FillUniform(next.data(), obs_size, -1, 1, 8, i);
    kernels::FillUniform(act.data(), action_size, -1, 1, 9, i);
    const double reward = std::sin(0.01 * i);
    const uint8_t term = i % 200 == 199, trunc = 0;
    replay.Add(obs.data(), act.data(), &reward, &term, &trunc, next.data());
  }
  replay.Sample(batch, 3, 0, impl_->batch);
}

UpdateProbe::~UpdateProbe() = default;

std::string UpdateProbe::Check() {
  for (int i = 0; i < 3; ++i) {
    if (impl_->td3) {
      const algo::Td3Stats s = impl_->td3->Update(impl_->batch, impl_->index++);
      if (!std::isfinite(s.critic_loss) || !std::isfinite(s.actor_loss)) {
        return "update produced a non-finite loss";
      }
      continue;
    }
    const algo::UpdateStats s = impl_->learner->Update(impl_->batch, impl_->index++);
    if (!std::isfinite(s.critic_loss) || !std::isfinite(s.actor_loss) ||
        !std::isfinite(s.value_loss)) {
      return "update produced a non-finite loss";
    }
  }
  return "";
}

void UpdateProbe::Update() {
  if (impl_->td3) {
    impl_->td3->Update(impl_->batch, impl_->index++);
  } else {
    impl_->learner->Update(impl_->batch, impl_->index++);
  }
}

double UpdateProbe::FlopsPerUpdate() const {
  return (impl_->td3 ? impl_->td3->UpdateFlopsPerSample() : impl_->learner->UpdateFlopsPerSample()) *
         impl_->batch_size;
}

double UpdateProbe::UpdatesPerSecond(double seconds) {
  const double start = Now();
  long n = 0;
  double now = start;
  do {
    Update();
    ++n;
    now = Now();
  } while (now - start < seconds);
  return n / (now - start);
}

struct ActProbe::Impl {
  std::unique_ptr<algo::BsacLearner> learner;
  std::vector<float> obs, action;
};

ActProbe::ActProbe(const std::string& preset, const std::string& task, int threads)
    : impl_(std::make_unique<Impl>()) {
  const vecenv::TaskSpec spec = vecenv::GetTaskSpec(task);
  algo::BsacConfig config;
  config.seed = 1;
  impl_->learner = std::make_unique<algo::BsacLearner>(
      algo::MakeBsnPreset(preset, spec.action_size), spec.obs_size,
      std::vector<float>(spec.action_size, 1.0f), config, threads);
  impl_->obs.resize(spec.obs_size);
  // A state of an episode under way: 100 steps of seeded uniform actions after a seeded reset,
  // resetting where an episode ends (Humanoid-v4 reports contact forces by then).
  const auto env = vecenv::MakeEnv(task, /*seed=*/1);
  env->Reset(impl_->obs.data());
  impl_->action.resize(spec.action_size);
  for (int i = 0; i < 100; ++i) {
    kernels::FillUniform(impl_->action.data(), spec.action_size, -1, 1, 5, i);
    const vecenv::StepResult r = env->Step(impl_->action.data(), impl_->obs.data());
    if (r.terminated || r.truncated) env->Reset(impl_->obs.data());
  }
}

ActProbe::~ActProbe() = default;

void ActProbe::Act() {
  impl_->learner->Act(impl_->obs.data(), 1, /*deterministic=*/true, 0, impl_->action.data());
}

namespace {

// Wall seconds of 50 calls.
double BatchSeconds(const std::function<void()>& call) {
  const double t0 = Now();
  for (int i = 0; i < 50; ++i) call();
  return Now() - t0;
}

// Median over batches of 50 calls of one call's wall time, in microseconds.
double MedianMicroseconds(const std::function<void()>& call, double seconds) {
  for (int i = 0; i < 20; ++i) call();  // warm up (workspace, caches)
  std::vector<double> per_call;
  const double start = Now();
  do {
    per_call.push_back(BatchSeconds(call) / 50 * 1e6);
  } while (Now() - start < seconds);
  std::nth_element(per_call.begin(), per_call.begin() + per_call.size() / 2, per_call.end());
  return per_call[per_call.size() / 2];
}

volatile float g_stream_sink = 0.0f;

}  // namespace

double ActProbe::Microseconds(double seconds) {
  return MedianMicroseconds([this] { Act(); }, seconds);
}

double ActProbe::WeightStreamMicroseconds(double seconds) {
  const kernels::ParamArena& p = impl_->learner->actor_params();
  return MedianMicroseconds([&p] { g_stream_sink = kernels::StreamSum(p.data(), p.size()); },
                            seconds);
}

double ActProbe::FloorRatio(double seconds) {
  const kernels::ParamArena& p = impl_->learner->actor_params();
  const std::function<void()> act = [this] { Act(); };
  const std::function<void()> stream = [&p] {
    g_stream_sink = kernels::StreamSum(p.data(), p.size());
  };
  for (int i = 0; i < 20; ++i) act(), stream();
  std::vector<double> ratios;
  const double start = Now();
  do {
    const double a = BatchSeconds(act);
    ratios.push_back(a / BatchSeconds(stream));
  } while (Now() - start < seconds);
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

int64_t ActProbe::weight_bytes() const {
  return impl_->learner->actor_params().size() * static_cast<int64_t>(sizeof(float));
}

}  // namespace bsac::perf
