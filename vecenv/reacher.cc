// Reacher-v4 (gym reacher_v4.py 0.26.2). See hopper.cc for the hooks. The reward is computed
// from the state before the step, as in gym.
#include "vecenv/reacher.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <stdexcept>

namespace bsac::vecenv {
namespace {

class Reacher final : public Env {
 public:
  Reacher(std::shared_ptr<const mjModel> model, Rng rng)
      : Env(model,
            {.name = "Reacher-v4",
             .model_file = "reacher.xml",
             .obs_size = 11,
             .frame_skip = 2,
             .max_episode_steps = 50},
            rng),
        fingertip_(mj_name2id(model.get(), mjOBJ_BODY, "fingertip")),
        target_(mj_name2id(model.get(), mjOBJ_BODY, "target")) {
    if (fingertip_ < 0 || target_ < 0 || model->nq != 4 || model->nv != 4) {
      throw std::runtime_error("reacher.xml: expected bodies fingertip and target, nq = nv = 4");
    }
  }

 protected:
  // qpos = qpos0 + U(-0.1, 0.1); the target qpos[2:4] = a goal drawn in U(-0.2, 0.2)^2 until
  // its norm is < 0.2; qvel = U(-0.005, 0.005) with the target's qvel[2:4] = 0.
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-0.1, 0.1);
    double gx = 0;
    double gy = 0;
    do {
      gx = rng.Uniform(-0.2, 0.2);
      gy = rng.Uniform(-0.2, 0.2);
    } while (!(std::sqrt(gx * gx + gy * gy) < 0.2));
    d->qpos[m->nq - 2] = gx;
    d->qpos[m->nq - 1] = gy;
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = rng.Uniform(-0.005, 0.005);
    d->qvel[m->nv - 2] = 0;
    d->qvel[m->nv - 1] = 0;
  }
  // reward = -|fingertip - target| - |a|^2, from the body positions before the step.
  void BeforeStep(const mjModel* m, const mjData* d, const double* action) override {
    double dist2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double v = d->xpos[3 * fingertip_ + k] - d->xpos[3 * target_ + k];
      dist2 += v * v;
    }
    reward_ = -std::sqrt(dist2) - SumSquares(action, m->nu);
  }
  // obs = cos(qpos[:2]), sin(qpos[:2]), qpos[2:], qvel[:2], fingertip - target.
  void Observe(const mjModel*, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Put(std::cos(d->qpos[0]));
    w.Put(std::cos(d->qpos[1]));
    w.Put(std::sin(d->qpos[0]));
    w.Put(std::sin(d->qpos[1]));
    w.Copy(d->qpos + 2, 2);
    w.Copy(d->qvel, 2);
    for (int k = 0; k < 3; ++k) w.Put(d->xpos[3 * fingertip_ + k] - d->xpos[3 * target_ + k]);
  }
  void Evaluate(const mjModel*, const mjData*, const double*, const double*, double* reward,
                bool* terminated) override {
    *reward = reward_;
    *terminated = false;
  }

 private:
  int fingertip_;
  int target_;
  double reward_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeReacher(std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<Reacher>(std::move(model), rng);
}

}  // namespace bsac::vecenv
