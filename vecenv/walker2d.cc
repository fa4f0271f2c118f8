// Walker2d (gym walker2d.py v0.21.0, walker2d_v3/v4.py 0.26.2). See hopper.cc for the hooks.
#include "vecenv/walker2d.h"

#include <mujoco/mujoco.h>

#include <string>

namespace bsac::vecenv {
namespace {

class Walker2d final : public Env {
 public:
  Walker2d(int version, std::shared_ptr<const mjModel> model, Rng rng)
      : Env(std::move(model),
            {.name = "Walker2d-v" + std::to_string(version),
             .model_file = "walker2d.xml",
             .obs_size = 17,
             .frame_skip = 4,
             .max_episode_steps = 1000},
            rng) {}

 protected:
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-kNoise, kNoise);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = rng.Uniform(-kNoise, kNoise);
  }
  void BeforeStep(const mjModel*, const mjData* d, const double*) override {
    x_before_ = d->qpos[0];
  }
  // obs = qpos[1:], clip(qvel, -10, 10).
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos + 1, m->nq - 1);
    w.Clip(d->qvel, m->nv, -10, 10);
  }
  // reward = (x' - x) / dt + 1 - 1e-3 |a|^2; healthy: 0.8 < z < 2, -1 < angle < 1 (strict; a
  // NaN state fails the comparisons and terminates).
  void Evaluate(const mjModel* m, const mjData* d, const double* action, const double*,
                double* reward, bool* terminated) override {
    *reward = (d->qpos[0] - x_before_) / spec().dt + 1.0 - 1e-3 * SumSquares(action, m->nu);
    const double z = d->qpos[1];
    const double angle = d->qpos[2];
    *terminated = !(z > 0.8 && z < 2.0 && angle > -1.0 && angle < 1.0);
  }

 private:
  static constexpr double kNoise = 5e-3;
  double x_before_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeWalker2d(int version, std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<Walker2d>(version, std::move(model), rng);
}

}  // namespace bsac::vecenv
