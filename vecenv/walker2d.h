// Walker2d-v2/v3/v4 (gym): obs[17] = qpos[1:9], clip(qvel, -10, 10); reward as Hopper;
// terminated unless 0.8 < qpos[1] < 2 and -1 < qpos[2] < 1.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeWalker2d(int version, std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
