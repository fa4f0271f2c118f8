// Swimmer-v4 (gym): obs[8] = qpos[2:], qvel; reward = x velocity - 1e-4 |a|^2; never terminates.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeSwimmer(std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
