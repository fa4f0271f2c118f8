// Task registry: name -> (model file, factory) -> Env. Tasks() is the one explicit list; names
// are case-exact, as in gym.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vecenv/env.h"

namespace bsac::vecenv {

using EnvFactory = std::unique_ptr<Env> (*)(std::shared_ptr<const mjModel> model, Rng rng);

struct TaskEntry {
  std::string_view name;        // "Hopper-v2"
  std::string_view model_file;  // "hopper.xml", in AssetDir()
  EnvFactory make;
};

// Every task, in a fixed order.
std::vector<TaskEntry> Tasks();
std::vector<std::string> TaskNames();

// Throws std::invalid_argument naming `name` and listing every known task.
TaskEntry FindTask(std::string_view name);

// Compiles the task's model file from AssetDir().
std::shared_ptr<const mjModel> LoadTaskModel(std::string_view name);

// One environment over `model` (which must be the task's model) with random stream
// (seed, env_id), as env `env_id` of a pool seeded `seed` draws.
std::unique_ptr<Env> MakeEnv(std::string_view name, std::shared_ptr<const mjModel> model,
                             std::uint64_t seed, std::uint64_t env_id = 0);
// Same, loading the model.
std::unique_ptr<Env> MakeEnv(std::string_view name, std::uint64_t seed,
                             std::uint64_t env_id = 0);

// The task's spec (loads its model once).
TaskSpec GetTaskSpec(std::string_view name);

}  // namespace bsac::vecenv
