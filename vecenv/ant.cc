// Ant-v4 (gym ant_v4.py 0.26.2, default use_contact_forces=False). See hopper.cc for the hooks.
#include "vecenv/ant.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <stdexcept>

namespace bsac::vecenv {
namespace {

class Ant final : public Env {
 public:
  Ant(std::shared_ptr<const mjModel> model, Rng rng)
      : Env(model,
            {.name = "Ant-v4",
             .model_file = "ant.xml",
             .obs_size = (model->nq - 2) + model->nv,
             .frame_skip = 5,
             .max_episode_steps = 1000},
            rng),
        torso_(mj_name2id(model.get(), mjOBJ_BODY, "torso")) {
    if (torso_ < 0) throw std::runtime_error("ant.xml has no body named torso");
  }

 protected:
  // qpos = qpos0 + U(-0.1, 0.1), qvel = 0.1 N(0, 1).
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-kNoise, kNoise);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = kNoise * rng.Normal();
  }
  void BeforeStep(const mjModel*, const mjData* d, const double*) override {
    x_before_ = d->xpos[3 * torso_];
  }
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos + 2, m->nq - 2);
    w.Copy(d->qvel, m->nv);
  }
  // reward = (torso x' - x) / dt + 1 - 0.5 |a|^2; healthy: [qpos, qvel] finite and
  // 0.2 <= qpos[2] <= 1.
  void Evaluate(const mjModel* m, const mjData* d, const double* action, const double*,
                double* reward, bool* terminated) override {
    *reward = (d->xpos[3 * torso_] - x_before_) / spec().dt + 1.0 -
              0.5 * SumSquares(action, m->nu);
    bool healthy = true;
    for (int i = 0; i < m->nq; ++i) healthy = healthy && std::isfinite(d->qpos[i]);
    for (int i = 0; i < m->nv; ++i) healthy = healthy && std::isfinite(d->qvel[i]);
    healthy = healthy && d->qpos[2] >= 0.2 && d->qpos[2] <= 1.0;
    *terminated = !healthy;
  }

 private:
  static constexpr double kNoise = 0.1;
  int torso_;
  double x_before_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeAnt(std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<Ant>(std::move(model), rng);
}

}  // namespace bsac::vecenv
