#include "algo/off_policy.h"

#include <algorithm>
#include <stdexcept>

namespace bsac::algo {

void OffPolicyLearner::InitCollection(const OffPolicySchedule& schedule, int obs_size,
                                      int action_size, int num_envs) {
  schedule_ = schedule;
  action_size_ = action_size;
  if (num_envs > 0) {
    replay_ = std::make_unique<ReplayBuffer>(schedule.replay_capacity, obs_size, action_size,
                                             num_envs);
  }
}

void OffPolicyLearner::Explore(const float* obs, int count, int64_t step, float* action) {
  if (step < schedule_.random_steps) {
    WarmupActions(action, count, action_size_, schedule_.seed, step);
  } else {
    Act(obs, count, false, ExplorationStream(step), action);
  }
}

int64_t OffPolicyLearner::learning_starts() const {
  return std::max<int64_t>(schedule_.random_steps, schedule_.batch);
}

void OffPolicyLearner::Observe(const Transitions& t) {
  if (!replay_) throw std::logic_error(algorithm() + " learner: Observe on one made without envs");
  replay_->Add(t.obs, t.action, t.reward, t.terminated, t.truncated, t.final_obs);
  episode_ended_ = false;
  for (int e = 0; e < replay_->num_envs(); ++e) {
    episode_ended_ = episode_ended_ || t.terminated[e] != 0 || t.truncated[e] != 0;
  }
}

void OffPolicyLearner::Learn(int64_t steps) {
  if (!replay_) throw std::logic_error(algorithm() + " learner: Learn on one made without envs");
  if (replay_->size() < schedule_.batch) return;
  // A checkpoint is written after Learn, so the flag never needs saving: a resumed run starts
  // with an Observe.
  if (schedule_.update_schedule == UpdateSchedule::kEpisodeEnd && !episode_ended_) return;
  const int64_t target =
      UpdatesDue(steps, learning_starts(), replay_->num_envs(), schedule_.updates_per_step);
  while (updates() < target) {
    const auto index = static_cast<uint64_t>(updates());
    replay_->Sample(schedule_.batch, schedule_.seed,
                    streams::Stream(streams::Purpose::kReplaySample, index), batch_);
    UpdateFromReplay(batch_, index);
    if (!Diverged().empty()) return;
  }
}

}  // namespace bsac::algo
