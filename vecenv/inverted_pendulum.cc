// InvertedPendulum-v4 (gym inverted_pendulum_v4.py 0.26.2). See hopper.cc for the hooks.
#include "vecenv/inverted_pendulum.h"

#include <mujoco/mujoco.h>

#include <cmath>

namespace bsac::vecenv {
namespace {

class InvertedPendulum final : public Env {
 public:
  InvertedPendulum(std::shared_ptr<const mjModel> model, Rng rng)
      : Env(model,
            {.name = "InvertedPendulum-v4",
             .model_file = "inverted_pendulum.xml",
             .obs_size = model->nq + model->nv,
             .frame_skip = 2,
             .max_episode_steps = 1000},
            rng) {}

 protected:
  // qpos = qpos0 + U(-0.01, 0.01), qvel = U(-0.01, 0.01).
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-0.01, 0.01);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = rng.Uniform(-0.01, 0.01);
  }
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos, m->nq);
    w.Copy(d->qvel, m->nv);
  }
  // reward = 1; terminated when obs is not all finite or |obs[1]| > 0.2.
  void Evaluate(const mjModel*, const mjData*, const double*, const double* obs, double* reward,
                bool* terminated) override {
    *reward = 1.0;
    bool finite = true;
    for (int i = 0; i < spec().obs_size; ++i) finite = finite && std::isfinite(obs[i]);
    *terminated = !finite || std::abs(obs[1]) > 0.2;
  }
};

}  // namespace

std::unique_ptr<Env> MakeInvertedPendulum(std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<InvertedPendulum>(std::move(model), rng);
}

}  // namespace bsac::vecenv
