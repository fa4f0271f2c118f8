// Swimmer-v4 (gym swimmer_v4.py 0.26.2). See hopper.cc for the hooks.
#include "vecenv/swimmer.h"

#include <mujoco/mujoco.h>

namespace bsac::vecenv {
namespace {

class Swimmer final : public Env {
 public:
  Swimmer(std::shared_ptr<const mjModel> model, Rng rng)
      : Env(model,
            {.name = "Swimmer-v4",
             .model_file = "swimmer.xml",
             .obs_size = (model->nq - 2) + model->nv,
             .frame_skip = 4,
             .max_episode_steps = 1000},
            rng) {}

 protected:
  // qpos = qpos0 + U(-0.1, 0.1), qvel = U(-0.1, 0.1).
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-kNoise, kNoise);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = rng.Uniform(-kNoise, kNoise);
  }
  void BeforeStep(const mjModel*, const mjData* d, const double*) override {
    x_before_ = d->qpos[0];
  }
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos + 2, m->nq - 2);
    w.Copy(d->qvel, m->nv);
  }
  // reward = (x' - x) / dt - 1e-4 |a|^2.
  void Evaluate(const mjModel* m, const mjData* d, const double* action, const double*,
                double* reward, bool* terminated) override {
    *reward = (d->qpos[0] - x_before_) / spec().dt - 1e-4 * SumSquares(action, m->nu);
    *terminated = false;
  }

 private:
  static constexpr double kNoise = 0.1;
  double x_before_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeSwimmer(std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<Swimmer>(std::move(model), rng);
}

}  // namespace bsac::vecenv
