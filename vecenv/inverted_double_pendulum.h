// InvertedDoublePendulum-v4 (gym): obs[11] = qpos[0], sin, cos of the angles, clip(qvel), clip(qfrc_constraint); reward = 10 - distance and velocity penalties; terminated when the tip's y <= 1.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeInvertedDoublePendulum(std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
