// Humanoid (gym humanoid.py v0.21.0, humanoid_v3/v4.py 0.26.2). See hopper.cc for the hooks.
// v2/v3 do not call mj_rnePostConstraint, so cfrc_ext stays zero (as in the paper's runs under
// MuJoCo 2.x) and so does the contact cost; v4 calls it and drops the contact cost instead.
#include "vecenv/humanoid.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <string>

namespace bsac::vecenv {
namespace {

class Humanoid final : public Env {
 public:
  Humanoid(int version, std::shared_ptr<const mjModel> model, Rng rng)
      : Env(model,
            {.name = "Humanoid-v" + std::to_string(version),
             .model_file = "humanoid.xml",
             .obs_size = (model->nq - 2) + model->nv + 22 * model->nbody + model->nv,
             .frame_skip = 5,
             .max_episode_steps = 1000,
             .rne_post_constraint = version >= 4},
            rng),
        version_(version) {
    for (int b = 0; b < model->nbody; ++b) total_mass_ += model->body_mass[b];
  }

 protected:
  void ResetState(const mjModel* m, mjData* d, Rng& rng) override {
    // The free joint's quaternion gets noise too and is not renormalised, as in gym.
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = m->qpos0[i] + rng.Uniform(-kNoise, kNoise);
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = rng.Uniform(-kNoise, kNoise);
  }
  void BeforeStep(const mjModel* m, const mjData* d, const double*) override {
    c_before_ = MassCentreX(m, d);
  }
  // obs = qpos[2:], qvel, cinert (nbody x 10), cvel (nbody x 6), qfrc_actuator, cfrc_ext
  // (nbody x 6), all bodies including the world; derived arrays lag the last substep.
  void Observe(const mjModel* m, const mjData* d, double* obs) const override {
    ObsWriter w(obs);
    w.Copy(d->qpos + 2, m->nq - 2);
    w.Copy(d->qvel, m->nv);
    w.Copy(d->cinert, 10 * m->nbody);
    w.Copy(d->cvel, 6 * m->nbody);
    w.Copy(d->qfrc_actuator, m->nv);
    w.Copy(d->cfrc_ext, 6 * m->nbody);
  }
  // reward = 1.25 (c' - c) / dt - 0.1 |a|^2 [- min(5e-7 |cfrc_ext|^2, 10) in v2/v3] + 5.
  // v2: done when z < 1 or z > 2; v3/v4: healthy when 1 < z < 2 (they differ only at z = 1, 2).
  void Evaluate(const mjModel* m, const mjData* d, const double* action, const double*,
                double* reward, bool* terminated) override {
    const double forward = 1.25 * (MassCentreX(m, d) - c_before_) / spec().dt;
    const double ctrl_cost = 0.1 * SumSquares(action, m->nu);
    double contact_cost = 0;
    if (version_ < 4) contact_cost = std::min(0.5e-6 * SumSquares(d->cfrc_ext, 6 * m->nbody), 10.0);
    *reward = forward + 5.0 - ctrl_cost - contact_cost;
    const double z = d->qpos[2];
    *terminated = version_ == 2 ? (z < 1.0 || z > 2.0) : !(z > 1.0 && z < 2.0);
  }

 private:
  // sum(body_mass * xipos) / sum(body_mass), x component.
  double MassCentreX(const mjModel* m, const mjData* d) const {
    double s = 0;
    for (int b = 0; b < m->nbody; ++b) s += m->body_mass[b] * d->xipos[3 * b];
    return s / total_mass_;
  }

  static constexpr double kNoise = 1e-2;
  int version_;
  double total_mass_ = 0;
  double c_before_ = 0;
};

}  // namespace

std::unique_ptr<Env> MakeHumanoid(int version, std::shared_ptr<const mjModel> model, Rng rng) {
  return std::make_unique<Humanoid>(version, std::move(model), rng);
}

}  // namespace bsac::vecenv
