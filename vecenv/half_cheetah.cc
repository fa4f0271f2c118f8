// HalfCheetah-v4 (gym half_cheetah_v4.py 0.26.2). See hopper.cc for the hooks.
#include "vecenv/half_cheetah.h"

#include <mujoco/mujoco.h>

namespace bsac::vecenv {
namespace {

class HalfCheetah final : public Env {
 public:
  HalfCheetah(std::shared_ptr<const mjModel> model, Rng rng)
      : Env(std::move(model),
            {.name = "HalfCheetah-v4",
             .model_file = "half_cheetah.xml",
             .obs_size = 17,
             .frame_skip = 5,
             .max_episode_steps = 1000},
            rng) {}

 protected:
  // qpos = qpos0 + U(-0.1, 0.1), qvel = 0.1 N(0, 1).
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-kNoise, kNoise);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = kNoise * rng.Normal();
  }
  void BeforeStep(const mjModel*, const mjData* d, const double*) override {
    x_before_ = d->qpos[0];
  }
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos + 1, m->nq - 1);
    w.Copy(d->qvel, m->nv);
  }
  // reward = (x' - x) / dt - 0.1 |a|^2.
  void Evaluate(const mjModel* m, const mjData* d, const double* action, const double*,
                double* reward, bool* terminated) override {
    *reward = (d->qpos[0] - x_before_) / spec().dt - 0.1 * SumSquares(action, m->nu);
    *terminated = false;
  }

 private:
  static constexpr double kNoise = 0.1;
  double x_before_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeHalfCheetah(std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<HalfCheetah>(std::move(model), rng);
}

}  // namespace bsac::vecenv
