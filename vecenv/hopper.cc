// Hopper, the annotated example of a task (gym hopper.py v0.21.0 and hopper_v3/v4.py 0.26.2).
// A task is an Env subclass with four hooks and a factory; registry.cc lists the factory.
#include "vecenv/hopper.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <string>

namespace bsac::vecenv {
namespace {

class Hopper final : public Env {
 public:
  Hopper(int version, std::shared_ptr<const mjModel> model, Rng rng)
      : Env(std::move(model),
            {.name = "Hopper-v" + std::to_string(version),
             .model_file = "hopper.xml",
             .obs_size = 11,
             .frame_skip = 4,
             .max_episode_steps = 1000},
            rng) {}

 protected:
  // qpos = qpos0 + U(-c, c), then qvel = U(-c, c): the draw order is part of the task.
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-kNoise, kNoise);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = rng.Uniform(-kNoise, kNoise);
  }
  // The reward is a velocity: keep x before the substeps (a member: one Env per environment).
  void BeforeStep(const mjModel*, const mjData* d, const double*) override {
    x_before_ = d->qpos[0];
  }
  // obs = qpos[1:], clip(qvel, -10, 10).
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos + 1, m->nq - 1);
    w.Clip(d->qvel, m->nv, -10, 10);
  }
  // reward = (x' - x) / dt + 1 - 1e-3 |a|^2 (the healthy bonus is paid on the last step too);
  // healthy: [qpos, qvel] finite, |[qpos, qvel][2:]| < 100, qpos[1] > 0.7, |qpos[2]| < 0.2.
  void Evaluate(const mjModel* m, const mjData* d, const double* action, const double*,
                double* reward, bool* terminated) override {
    const double dt = spec().dt;
    *reward = (d->qpos[0] - x_before_) / dt + 1.0 - 1e-3 * SumSquares(action, m->nu);
    bool healthy = true;
    for (int i = 0; i < m->nq + m->nv; ++i) {
      const double s = i < m->nq ? d->qpos[i] : d->qvel[i - m->nq];
      healthy = healthy && std::isfinite(s) && (i < 2 || std::abs(s) < 100);
    }
    healthy = healthy && d->qpos[1] > 0.7 && std::abs(d->qpos[2]) < 0.2;
    *terminated = !healthy;
  }

 private:
  static constexpr double kNoise = 5e-3;
  double x_before_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeHopper(int version, std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<Hopper>(version, std::move(model), rng);
}

}  // namespace bsac::vecenv
