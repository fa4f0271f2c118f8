// The collection side every off-policy learner (BSAC, SAC, TD3, DDPG) shares: uniform warm-up
// actions, then the policy's exploration; a replay of the transitions; updates_per_step updates
// per env step once learning has started, each on a batch sampled by update index.
#pragma once

#include <cstdint>
#include <memory>

#include "algo/learner.h"
#include "algo/replay.h"
#include "algo/settings.h"

namespace bsac::algo {

// When the updates due (UpdatesDue) run: after every env step, or only after a step in which an
// episode ended (any env's, as SB3's train_freq=(1, "episode") counts them; with several envs
// the others' policies then change mid-episode), all those due by then at once, so that with
// one env the policy stays fixed within an episode. Both schedules make the same number of
// updates by an episode's end. The second has the timing of the TD3 paper's code of its time
// (`policy.train(replay_buffer, episode_timesteps)` at each episode's end); that code also
// trained from its first episode on, random phase included, where ours counts updates from
// learning_starts().
enum class UpdateSchedule { kEveryStep, kEpisodeEnd };

struct OffPolicySchedule {
  int batch = 256;
  int64_t replay_capacity = 1000000;
  int64_t random_steps = 5000;
  double updates_per_step = 1.0;
  uint64_t seed = 0;
  UpdateSchedule update_schedule = UpdateSchedule::kEveryStep;
};

// The settings every off-policy config C has (fields bsn, updates_per_step, update_schedule,
// random_steps, hidden, batch, replay_capacity, gamma, tau, actor_lr), as lines of its table; `bsn_help` says
// what the actor structure means for the algorithm. The critic's learning rate and everything
// else are the algorithm's own lines.
template <typename C>
SettingsTable<C>& AddOffPolicySettings(SettingsTable<C>& t, const std::string& bsn_help) {
  return t.Add("bsn", &C::bsn, bsn_help)
      .Add("updates_per_step", &C::updates_per_step, "gradient updates per env step",
           AtLeast(0.0))
      .Choice("update_schedule", &C::update_schedule,
              {{"step", UpdateSchedule::kEveryStep}, {"episode", UpdateSchedule::kEpisodeEnd}},
              "when the updates due run: step (after every env step) or episode (after a step "
              "in which an episode ended, all due by then: with one env the policy is fixed "
              "within episodes, the timing of the TD3 paper's code of its time)")
      .Add("random_steps", &C::random_steps, "uniform-random steps before learning",
           AtLeast<int64_t>(0))
      .Add("hidden", &C::hidden, "hidden width of every network (multiple of 16)",
           {[](const int& h) { return h > 0 && h % 16 == 0; }, "a positive multiple of 16"})
      .Add("batch", &C::batch, "minibatch size", Positive<int>())
      .Add("replay_capacity", &C::replay_capacity, "replay capacity in transitions",
           Positive<int64_t>(), {"--replay"})
      .Add("gamma", &C::gamma, "discount", InRange(0.0, 1.0))
      .Add("tau", &C::tau, "target smoothing coefficient, in (0, 1]",
           {[](const double& x) { return x > 0 && x <= 1; }, "in (0, 1]"})
      .Add("actor_lr", &C::actor_lr, "actor learning rate", Positive<double>())
      .Check([](const C& c) {
        return c.replay_capacity >= c.batch ? std::string()
                                            : "replay_capacity must be at least batch";
      });
}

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
  bool episode_ended_ = false;  // some env's episode ended in the last Observe
  std::unique_ptr<ReplayBuffer> replay_;
  ReplayBatch batch_;
};

}  // namespace bsac::algo
