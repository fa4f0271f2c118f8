// One environment: action[A] -> ctrl -> frame_skip x mj_step -> obs[O] (double, handed out as
// float32), reward, terminated, truncated. A task is a subclass that fills four hooks (see
// hopper.cc for an annotated one); the pool (pool.h) adds batching, threads and autoreset.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vecenv/rng.h"

struct mjModel_;
typedef struct mjModel_ mjModel;  // NOLINT: MuJoCo's own spelling
struct mjData_;
typedef struct mjData_ mjData;  // NOLINT: MuJoCo's own spelling

namespace bsac::vecenv {

// What a task is, as the trainer sees it.
struct TaskSpec {
  std::string name;        // "Hopper-v2"
  std::string model_file;  // "hopper.xml", in AssetDir()
  int obs_size = 0;        // O
  int action_size = 0;     // A = nu
  std::vector<double> action_low;   // [A], actuator_ctrlrange[:, 0]
  std::vector<double> action_high;  // [A], actuator_ctrlrange[:, 1]
  std::vector<std::string> actuator_names;  // [A], action order; unnamed: the joint's name
  double dt = 0;           // timestep * frame_skip: seconds per env step
  int frame_skip = 0;      // mj_step calls per env step
  int max_episode_steps = 0;  // truncated when an episode reaches this many steps
  int nq = 0;              // qpos size
  int nv = 0;              // qvel size
};

// What a task subclass tells the base class.
struct TaskConfig {
  std::string name;
  std::string model_file;
  int obs_size = 0;
  int frame_skip = 1;
  int max_episode_steps = 1000;
  // gym v4 calls mj_rnePostConstraint after the substeps (fills cacc, cfrc_int, cfrc_ext). It
  // never feeds back into the dynamics, so we call it only for tasks whose observation or reward
  // reads those arrays (Humanoid-v4).
  bool rne_post_constraint = false;
};

struct StepResult {
  double reward = 0;
  bool terminated = false;
  bool truncated = false;  // time limit; can be true together with terminated
  // MuJoCo found a bad qpos, qvel or qacc (mjWARN_BADQPOS/BADQVEL/BADQACC) during the step and
  // reset the simulation. The step then reports terminated, reward 0, and as observation the
  // last valid one (the observation before the step).
  bool diverged = false;
};

class Env {
 public:
  Env(std::shared_ptr<const mjModel> model, const TaskConfig& config, Rng rng);
  virtual ~Env();
  Env(const Env&) = delete;
  Env& operator=(const Env&) = delete;

  const TaskSpec& spec() const { return spec_; }

  // Starts an episode (mj_resetData, the task's noise, mj_forward); writes obs[O].
  void Reset(float* obs);
  // One env step. action[A] goes into ctrl unclipped (MuJoCo clamps to ctrlrange itself; the
  // control costs see the unclipped action). Writes obs[O]. Never resets by itself.
  StepResult Step(const float* action, float* obs);

  // State access, e.g. to start a reference computation from the same reset state.
  void GetState(double* qpos, double* qvel) const;  // qpos[nq], qvel[nv]
  // The state the last Reset drew (qpos[nq], qvel[nv]) before its mj_forward, which
  // renormalises free-joint quaternions in qpos in place (not bit-idempotently): mj_resetData,
  // writing this state and mj_forward reproduce the reset bit for bit.
  void GetResetState(double* qpos, double* qvel) const;
  // Writes qpos, qvel, then mj_forward; the episode (step count, return) continues.
  void SetState(const double* qpos, const double* qvel);
  // The observation of the current state, as Step and Reset hand it out.
  void Observe(float* obs);

  // The whole state of this env as bytes: the simulation (MuJoCo's mjData arena, so derived
  // quantities and solver warm starts included), the episode counters, the last observation
  // and action, and the random stream. Restore() into an env of the same task continues bit
  // for bit as this one would. Throws std::invalid_argument for bytes of another task or
  // damaged bytes, and then changes nothing.
  std::string Snapshot() const;
  void Restore(const std::string& snapshot);

  int episode_step() const { return episode_step_; }      // steps taken in this episode
  double episode_return() const { return episode_return_; }  // sum of its rewards
  Rng& rng() { return rng_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_; }

 protected:
  // Hooks of a task. `d` is this env's data, `m` the shared model (read-only).
  // After mj_resetData: write qpos and qvel (the base calls mj_forward afterwards).
  virtual void ResetState(const mjModel* m, mjData* d, Rng& rng) = 0;
  // Before the substeps: remember what the reward needs from the old state (e.g. x).
  virtual void BeforeStep(const mjModel* /*m*/, const mjData* /*d*/, const double* /*action*/) {}
  // After the substeps: obs[O] from the new state, in double.
  virtual void Observe(const mjModel* m, const mjData* d, double* obs) const = 0;
  // After Observe: reward and termination. action[A] as double (= ctrl).
  virtual void Evaluate(const mjModel* m, const mjData* d, const double* action,
                        const double* obs, double* reward, bool* terminated) = 0;

 private:
  void WriteObs(float* obs) const;

  std::shared_ptr<const mjModel> model_;
  mjData* data_ = nullptr;
  TaskSpec spec_;
  bool rne_post_constraint_ = false;
  Rng rng_;
  std::vector<double> obs_;     // [O], the last observation, in double
  std::vector<double> action_;  // [A], the last action, in double
  std::vector<double> reset_qpos_, reset_qvel_;  // [nq], [nv], drawn by the last Reset
  int episode_step_ = 0;
  double episode_return_ = 0;
};

// obs writer for Observe hooks: appends copies and clipped copies.
class ObsWriter {
 public:
  explicit ObsWriter(double* obs) : p_(obs) {}
  void Copy(const double* src, int n) {
    for (int i = 0; i < n; ++i) *p_++ = src[i];
  }
  void Clip(const double* src, int n, double lo, double hi) {
    for (int i = 0; i < n; ++i) *p_++ = src[i] < lo ? lo : (src[i] > hi ? hi : src[i]);
  }
  void Put(double x) { *p_++ = x; }
  const double* end() const { return p_; }

 private:
  double* p_;
};

// Sum of squares of x[n].
inline double SumSquares(const double* x, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += x[i] * x[i];
  return s;
}

}  // namespace bsac::vecenv
