#include "vecenv/c_api.h"

#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <string>
#include <utility>

#include "vecenv/env.h"
#include "vecenv/mujoco_version.h"
#include "vecenv/registry.h"

struct bsac_env {
  std::unique_ptr<bsac::vecenv::Env> env;
  bool ended = true;  // no episode started yet, or the last one ended
};

namespace {

thread_local std::string last_error;

int Fail(std::string message) {
  last_error = std::move(message);
  return -1;
}

}  // namespace

extern "C" {

const char* bsac_env_last_error(void) { return last_error.c_str(); }

const char* bsac_env_version(void) {
  static const std::string version = [] {
    try {
      return "bsac " BSAC_ENV_VERSION ", MuJoCo " +
             bsac::vecenv::FormatMujocoVersion(bsac::vecenv::CurrentMujocoVersion().library);
    } catch (const std::exception&) {
      return std::string();
    }
  }();
  return version.c_str();
}

const char* bsac_env_task_names(void) {
  static const std::string names = [] {
    std::string s;
    try {
      for (const std::string& n : bsac::vecenv::TaskNames()) s += (s.empty() ? "" : ",") + n;
    } catch (const std::exception&) {
      s.clear();
    }
    return s;
  }();
  return names.c_str();
}

bsac_env* bsac_env_create(const char* task, uint64_t seed, uint64_t env_id) {
  if (task == nullptr) {
    Fail("bsac_env_create: task name is NULL");
    return nullptr;
  }
  try {
    bsac::vecenv::CheckMujocoVersion(bsac::vecenv::CurrentMujocoVersion());
    auto handle = std::make_unique<bsac_env>();
    handle->env = bsac::vecenv::MakeEnv(task, seed, env_id);
    last_error.clear();
    return handle.release();
  } catch (const std::exception& e) {
    Fail(e.what());
    return nullptr;
  }
}

void bsac_env_destroy(bsac_env* env) { delete env; }

int bsac_env_obs_size(const bsac_env* env) { return env->env->spec().obs_size; }
int bsac_env_action_size(const bsac_env* env) { return env->env->spec().action_size; }
int bsac_env_max_episode_steps(const bsac_env* env) {
  return env->env->spec().max_episode_steps;
}
double bsac_env_dt(const bsac_env* env) { return env->env->spec().dt; }

void bsac_env_action_bounds(const bsac_env* env, double* low, double* high) {
  const auto& spec = env->env->spec();
  for (int j = 0; j < spec.action_size; ++j) {
    low[j] = spec.action_low[j];
    high[j] = spec.action_high[j];
  }
}

int bsac_env_reset(bsac_env* env, float* obs) {
  try {
    env->env->Reset(obs);
  } catch (const std::exception& e) {
    env->ended = true;
    return Fail(std::string("bsac_env_reset: ") + e.what());
  }
  env->ended = false;
  return 0;
}

int bsac_env_step(bsac_env* env, const float* action, float* obs, double* reward) {
  if (env->ended) {
    return Fail("bsac_env_step: the episode has ended (or was never started); call "
                "bsac_env_reset first");
  }
  const int a = env->env->spec().action_size;
  for (int j = 0; j < a; ++j) {
    if (!std::isfinite(action[j])) {
      return Fail("bsac_env_step: action[" + std::to_string(j) + "] is " +
                  std::to_string(action[j]) + "; actions must be finite");
    }
  }
  bsac::vecenv::StepResult r;
  try {
    r = env->env->Step(action, obs);
  } catch (const std::exception& e) {
    env->ended = true;  // MuJoCo's state after its error is not one to go on from
    return Fail(std::string("bsac_env_step: ") + e.what() + "; reset the env to go on");
  }
  *reward = r.reward;
  env->ended = r.terminated || r.truncated;
  return (r.terminated ? BSAC_ENV_TERMINATED : 0) | (r.truncated ? BSAC_ENV_TRUNCATED : 0) |
         (r.diverged ? BSAC_ENV_DIVERGED : 0);
}

size_t bsac_env_snapshot(const bsac_env* env, char* bytes, size_t capacity) {
  // One leading byte: whether the episode has ended (the wrapper's own state).
  std::string s;
  try {
    s = env->env->Snapshot();
  } catch (const std::exception& e) {
    Fail(std::string("bsac_env_snapshot: ") + e.what());
    return 0;
  }
  if (capacity >= s.size() + 1) {
    bytes[0] = env->ended ? 1 : 0;
    std::memcpy(bytes + 1, s.data(), s.size());
  }
  return s.size() + 1;
}

int bsac_env_restore(bsac_env* env, const char* bytes, size_t size) {
  if (size < 1 || (bytes[0] != 0 && bytes[0] != 1)) {
    return Fail("bsac_env_restore: not a bsac_env snapshot");
  }
  try {
    env->env->Restore(std::string(bytes + 1, size - 1));  // checks before it changes anything
  } catch (const std::exception& e) {
    return Fail(std::string("bsac_env_restore: ") + e.what());
  }
  env->ended = bytes[0] == 1;
  return 0;
}

}  // extern "C"
