// Reacher-v4 (gym): obs[11] = cos, sin of the arm angles, target, arm velocities, fingertip - target; reward = -|fingertip - target| - |a|^2 (before the step); 50 steps.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeReacher(std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
