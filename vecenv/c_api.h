/* A C interface to one task env, for Python's ctypes (tools/bsac_env.py) and other foreign
   function interfaces. It is the same env that `bsac train` steps: same seeds, same bits.
   Built as the shared library libbsac_env.so. Errors never abort: a call that fails returns
   NULL or -1 and leaves its message in bsac_env_last_error(). */
#ifndef BSAC_VECENV_C_API_H_
#define BSAC_VECENV_C_API_H_

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define BSAC_ENV_API __attribute__((visibility("default")))
#else
#define BSAC_ENV_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef struct bsac_env bsac_env;

/* Flags of bsac_env_step's result. */
enum { BSAC_ENV_TERMINATED = 1, BSAC_ENV_TRUNCATED = 2, BSAC_ENV_DIVERGED = 4 };

/* The message of the last failed call on this thread ("" when none failed). */
BSAC_ENV_API const char* bsac_env_last_error(void);
/* "bsac <version>, MuJoCo <version>". */
BSAC_ENV_API const char* bsac_env_version(void);
/* The known task names, comma-separated. */
BSAC_ENV_API const char* bsac_env_task_names(void);

/* Env `env_id` of a pool seeded `seed` (the random stream `bsac train --seed` gives env_id).
   NULL for an unknown task or a model that does not load. */
BSAC_ENV_API bsac_env* bsac_env_create(const char* task, uint64_t seed, uint64_t env_id);
BSAC_ENV_API void bsac_env_destroy(bsac_env* env);

BSAC_ENV_API int bsac_env_obs_size(const bsac_env* env);
BSAC_ENV_API int bsac_env_action_size(const bsac_env* env);
BSAC_ENV_API int bsac_env_max_episode_steps(const bsac_env* env);
/* Seconds of simulated time per step. */
BSAC_ENV_API double bsac_env_dt(const bsac_env* env);
/* low[A], high[A]: the actuators' control range. */
BSAC_ENV_API void bsac_env_action_bounds(const bsac_env* env, double* low, double* high);

/* Starts an episode; writes obs[O]. 0, or -1 when MuJoCo reported an error. */
BSAC_ENV_API int bsac_env_reset(bsac_env* env, float* obs);
/* One step with action[A] in the env's units (unclipped, as gym passes it to MuJoCo). Writes
   obs[O] and *reward; returns the flags above. An episode that ended (terminated or truncated)
   must be reset before the next step. -1 for a non-finite action or a step after the end, with
   nothing changed, or for an error MuJoCo reported during the step (then the env must be reset
   before it steps again). No C++ exception leaves any of these functions. */
BSAC_ENV_API int bsac_env_step(bsac_env* env, const float* action, float* obs, double* reward);

/* The whole state of the env (simulation, episode counters, random stream) as bytes, for exact
   resume. Writes at most `capacity` bytes to `bytes` and returns the size of the snapshot: call
   with capacity 0 to learn it; 0 on failure. */
BSAC_ENV_API size_t bsac_env_snapshot(const bsac_env* env, char* bytes, size_t capacity);
/* Continues from a snapshot of an env of the same task, bit for bit. -1 for bytes of another
   task or damaged bytes, with nothing changed. */
BSAC_ENV_API int bsac_env_restore(bsac_env* env, const char* bytes, size_t size);

#ifdef __cplusplus
}
#endif

#endif /* BSAC_VECENV_C_API_H_ */
