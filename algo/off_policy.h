// The collection side every off-policy learner (BSAC, SAC, TD3, DDPG) shares: uniform warm-up
// actions, then the policy's exploration; a replay of the transitions; updates_per_step updates
// per env step once learning has started, each on a batch sampled by update index.
#pragma once

#include <cstdint>
#include <memory>

#include "algo/learner.h"
#include "algo/replay.h"

namespace bsac::algo {

struct OffPolicySchedule {
  int batch = 256;
  int64_t replay_capacity = 1000000;
  int64_t random_steps = 5000;
  double updates_per_step = 1.0;
  uint64_t seed = 0;
};

class OffPolicyLearner : public Learner {
 public:
  void Explore(const float* obs, int count, int64_t step, float* action) override;
  int64_t learning_starts() const override;
  void Observe(const Transitions& t) override;
  void Learn(int64_t steps) override;
  ReplayBuffer* replay() override { return replay_.get(); }

 protected:
  // Without num_envs the learner only updates from given batches; with it, it keeps a replay.
  void InitCollection(const OffPolicySchedule& schedule, int obs_size, int action_size,
                      int num_envs);
  // One update on a sampled batch (it counts itself in updates()).
  virtual void UpdateFromReplay(const ReplayBatch& batch, uint64_t update_index) = 0;

 private:
  OffPolicySchedule schedule_;
  int action_size_ = 0;
  std::unique_ptr<ReplayBuffer> replay_;
  ReplayBatch batch_;
};

}  // namespace bsac::algo
