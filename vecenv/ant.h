// Ant-v4 (gym, default arguments: no contact forces): obs[27] = qpos[2:], qvel; reward = torso x velocity + 1 - 0.5 |a|^2; terminated unless finite and 0.2 <= z <= 1.
#pragma once

#include <memory>

#include "vecenv/env.h"

namespace bsac::vecenv {

std::unique_ptr<Env> MakeAnt(std::shared_ptr<const mjModel> model, Rng rng);

}  // namespace bsac::vecenv
