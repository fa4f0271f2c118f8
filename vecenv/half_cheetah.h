// HalfCheetah-v4 (gym): obs[17] = qpos[1:], qvel; reward = forward velocity - 0.1 |a|^2; never terminates.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeHalfCheetah(std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
