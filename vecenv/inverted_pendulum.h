// InvertedPendulum-v4 (gym): obs[4] = qpos, qvel; reward 1; terminated when obs is not finite or |qpos[1]| > 0.2.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeInvertedPendulum(std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
