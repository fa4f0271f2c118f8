// Hopper-v2/v3/v4 (gym): obs[11] = qpos[1:6], clip(qvel, -10, 10); reward = forward velocity
// + 1 - 1e-3 |a|^2; terminated when unhealthy. hopper.cc is the annotated example of a task.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

// version: 2, 3 or 4 (identical formulas at gym's default arguments).
std::unique_ptr<Env> MakeHopper(int version, std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
