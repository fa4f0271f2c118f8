// Humanoid-v2/v3/v4 (gym): obs[376] = qpos[2:], qvel, cinert, cvel, qfrc_actuator, cfrc_ext;
// reward = 1.25 * mass-centre x velocity - 0.1 |a|^2 (- contact cost in v2/v3) + 5;
// terminated when qpos[2] leaves [1, 2].
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeHumanoid(int version, std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
