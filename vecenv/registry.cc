#include "vecenv/registry.h"

#include <stdexcept>

#include "vecenv/ant.h"
#include "vecenv/half_cheetah.h"
#include "vecenv/hopper.h"
#include "vecenv/humanoid.h"
#include "vecenv/inverted_double_pendulum.h"
#include "vecenv/inverted_pendulum.h"
#include "vecenv/model.h"
#include "vecenv/reacher.h"
#include "vecenv/swimmer.h"
#include "vecenv/walker2d.h"

namespace bsac::vecenv {

using Model = std::shared_ptr<const mjModel>;

std::vector<TaskEntry> Tasks() {
  return {
      {"Hopper-v2", "hopper.xml", [](Model m, Rng r) { return MakeHopper(2, m, r); }},
      {"Hopper-v3", "hopper.xml", [](Model m, Rng r) { return MakeHopper(3, m, r); }},
      {"Hopper-v4", "hopper.xml", [](Model m, Rng r) { return MakeHopper(4, m, r); }},
      {"Walker2d-v2", "walker2d.xml", [](Model m, Rng r) { return MakeWalker2d(2, m, r); }},
      {"Walker2d-v3", "walker2d.xml", [](Model m, Rng r) { return MakeWalker2d(3, m, r); }},
      {"Walker2d-v4", "walker2d.xml", [](Model m, Rng r) { return MakeWalker2d(4, m, r); }},
      {"Humanoid-v2", "humanoid.xml", [](Model m, Rng r) { return MakeHumanoid(2, m, r); }},
      {"Humanoid-v3", "humanoid.xml", [](Model m, Rng r) { return MakeHumanoid(3, m, r); }},
      {"Humanoid-v4", "humanoid.xml", [](Model m, Rng r) { return MakeHumanoid(4, m, r); }},
      {"HalfCheetah-v4", "half_cheetah.xml", MakeHalfCheetah},
      {"Ant-v4", "ant.xml", MakeAnt},
      {"Swimmer-v4", "swimmer.xml", MakeSwimmer},
      {"Reacher-v4", "reacher.xml", MakeReacher},
      {"InvertedPendulum-v4", "inverted_pendulum.xml", MakeInvertedPendulum},
      {"InvertedDoublePendulum-v4", "inverted_double_pendulum.xml", MakeInvertedDoublePendulum},
  };
}

std::vector<std::string> TaskNames() {
  std::vector<std::string> names;
  for (const TaskEntry& t : Tasks()) names.emplace_back(t.name);
  return names;
}

TaskEntry FindTask(std::string_view name) {
  std::string known;
  for (const TaskEntry& t : Tasks()) {
    if (t.name == name) return t;
    known += (known.empty() ? "" : ", ") + std::string(t.name);
  }
  throw std::invalid_argument("unknown task \"" + std::string(name) +
                              "\" (names are case-exact); known tasks: " + known);
}

std::shared_ptr<const mjModel> LoadTaskModel(std::string_view name) {
  return LoadModel(AssetPath(FindTask(name).model_file));
}

std::unique_ptr<Env> MakeEnv(std::string_view name, std::shared_ptr<const mjModel> model,
                             std::uint64_t seed, std::uint64_t env_id) {
  return FindTask(name).make(std::move(model), Rng::ForStream(seed, env_id));
}

std::unique_ptr<Env> MakeEnv(std::string_view name, std::uint64_t seed, std::uint64_t env_id) {
  return MakeEnv(name, LoadTaskModel(name), seed, env_id);
}

TaskSpec GetTaskSpec(std::string_view name) { return MakeEnv(name, 0)->spec(); }

}  // namespace bsac::vecenv
