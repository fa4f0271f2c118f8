// InvertedDoublePendulum-v4 (gym inverted_double_pendulum_v4.py 0.26.2). See hopper.cc.
#include "vecenv/inverted_double_pendulum.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <stdexcept>

namespace bsac::vecenv {
namespace {

class InvertedDoublePendulum final : public Env {
 public:
  InvertedDoublePendulum(std::shared_ptr<const mjModel> model, Rng rng)
      : Env(model,
            {.name = "InvertedDoublePendulum-v4",
             .model_file = "inverted_double_pendulum.xml",
             .obs_size = 1 + 2 * (model->nq - 1) + 2 * model->nv,
             .frame_skip = 5,
             .max_episode_steps = 1000},
            rng),
        tip_(mj_name2id(model.get(), mjOBJ_SITE, "tip")) {
    if (tip_ < 0 || model->nv < 3) {
      throw std::runtime_error("inverted_double_pendulum.xml: expected a site tip and nv = 3");
    }
  }

 protected:
  // qpos = qpos0 + U(-0.1, 0.1), qvel = 0.1 N(0, 1).
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-0.1, 0.1);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = 0.1 * rng.Normal();
  }
  // obs = qpos[:1], sin(qpos[1:]), cos(qpos[1:]), clip(qvel, -10, 10),
  // clip(qfrc_constraint, -10, 10).
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Put(d->qpos[0]);
    for (int i = 1; i < m->nq; ++i) w.Put(std::sin(d->qpos[i]));
    for (int i = 1; i < m->nq; ++i) w.Put(std::cos(d->qpos[i]));
    w.Clip(d->qvel, m->nv, -10, 10);
    w.Clip(d->qfrc_constraint, m->nv, -10, 10);
  }
  // (x, _, y) = site_xpos[tip] (gym: site_xpos[0], the only site); reward = 10 - (0.01 x^2 + (y - 2)^2) - (1e-3 v1^2 + 5e-3 v2^2)
  // with (v1, v2) = qvel[1:3]; terminated when y <= 1.
  void Evaluate(const mjModel*, const mjData* d, const double*, const double*, double* reward,
                bool* terminated) override {
    const double x = d->site_xpos[3 * tip_];
    const double y = d->site_xpos[3 * tip_ + 2];
    const double dist_penalty = 0.01 * x * x + (y - 2) * (y - 2);
    const double v1 = d->qvel[1];
    const double v2 = d->qvel[2];
    const double vel_penalty = 1e-3 * v1 * v1 + 5e-3 * v2 * v2;
    *reward = 10.0 - dist_penalty - vel_penalty;
    *terminated = y <= 1;
  }

 private:
  int tip_;
};

}  // namespace

std::unique_ptr<Env> MakeInvertedDoublePendulum(std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<InvertedDoublePendulum>(std::move(model), rng);
}

}  // namespace bsac::vecenv
