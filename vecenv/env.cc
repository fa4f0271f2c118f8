#include "vecenv/env.h"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include <mujoco/mujoco.h>

#include <algorithm>
#include <stdexcept>

#include "vecenv/mujoco_handlers.h"

namespace bsac::vecenv {
namespace {

// The warnings after which mj_step resets the simulation by itself.
constexpr int kAutoResetWarnings[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC};

}  // namespace

Env::Env(std::shared_ptr<const mjModel> model, const TaskConfig& config, Rng rng)
    : model_(std::move(model)), rne_post_constraint_(config.rne_post_constraint), rng_(rng) {
  InstallMujocoHandlers();
  if (model_ == nullptr) throw std::invalid_argument("Env " + config.name + ": null model");
  const mjModel* m = model_.get();
  spec_.name = config.name;
  spec_.model_file = config.model_file;
  spec_.obs_size = config.obs_size;
  spec_.action_size = m->nu;
  spec_.frame_skip = config.frame_skip;
  spec_.max_episode_steps = config.max_episode_steps;
  spec_.dt = m->opt.timestep * config.frame_skip;
  spec_.nq = m->nq;
  spec_.nv = m->nv;
  for (int j = 0; j < m->nu; ++j) {
    const bool limited = m->actuator_ctrllimited[j] != 0;
    spec_.action_low.push_back(limited ? m->actuator_ctrlrange[2 * j] : -mjMAXVAL);
    spec_.action_high.push_back(limited ? m->actuator_ctrlrange[2 * j + 1] : mjMAXVAL);
    // Unnamed actuators (gym's hopper.xml, walker2d.xml, ant.xml ...) go by their joint's name.
    const char* name = mj_id2name(m, mjOBJ_ACTUATOR, j);
    if (name == nullptr && m->actuator_trntype[j] == mjTRN_JOINT) {
      name = mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * j]);
    }
    spec_.actuator_names.emplace_back(name != nullptr ? name : "");
  }
  obs_.assign(config.obs_size, 0.0);
  action_.assign(m->nu, 0.0);
  reset_qpos_.assign(m->qpos0, m->qpos0 + m->nq);
  reset_qvel_.assign(m->nv, 0.0);
  data_ = mj_makeData(m);
  if (data_ == nullptr) throw std::runtime_error("Env " + config.name + ": mj_makeData failed");
}

Env::~Env() { mj_deleteData(data_); }

void Env::Reset(float* obs) {
  const mjModel* m = model_.get();
  mj_resetData(m, data_);
  ResetState(m, data_, rng_);
  std::copy_n(data_->qpos, m->nq, reset_qpos_.data());
  std::copy_n(data_->qvel, m->nv, reset_qvel_.data());
  mj_forward(m, data_);
  episode_step_ = 0;
  episode_return_ = 0;
  Observe(m, data_, obs_.data());
  WriteObs(obs);
}

StepResult Env::Step(const float* action, float* obs) {
  const mjModel* m = model_.get();
  mjData* d = data_;
  const int nu = m->nu;
  for (int j = 0; j < nu; ++j) action_[j] = action[j];
  BeforeStep(m, d, action_.data());
  std::copy_n(action_.data(), nu, d->ctrl);
  for (int w : kAutoResetWarnings) d->warning[w].number = 0;
  for (int k = 0; k < spec_.frame_skip; ++k) mj_step(m, d);
  StepResult result;
  for (int w : kAutoResetWarnings) result.diverged |= d->warning[w].number > 0;
  if (result.diverged) {
    result.terminated = true;  // obs_ keeps the last valid observation
  } else {
    if (rne_post_constraint_) mj_rnePostConstraint(m, d);
    Observe(m, d, obs_.data());
    Evaluate(m, d, action_.data(), obs_.data(), &result.reward, &result.terminated);
  }
  ++episode_step_;
  episode_return_ += result.reward;
  result.truncated = episode_step_ >= spec_.max_episode_steps;
  WriteObs(obs);
  return result;
}

namespace {

constexpr char kSnapshotMagic[8] = {'B', 'S', 'A', 'C', 'E', 'N', 'V', '1'};

template <typename T>
void Put(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}
void PutBytes(std::string& out, const void* data, size_t bytes) {
  Put(out, static_cast<uint64_t>(bytes));
  out.append(static_cast<const char*>(data), bytes);
}

// Reads fields back in order; any overrun is a damaged snapshot.
struct Reader {
  const std::string& in;
  size_t pos = 0;
  template <typename T>
  T Get() {
    T value;
    Need(sizeof value);
    std::memcpy(&value, in.data() + pos, sizeof value);
    pos += sizeof value;
    return value;
  }
  std::string_view GetBytes(size_t expected) {
    const auto bytes = Get<uint64_t>();
    if (expected != SIZE_MAX && bytes != expected) {
      throw std::invalid_argument("env snapshot: a block has " + std::to_string(bytes) +
                                  " bytes, this env needs " + std::to_string(expected) +
                                  " (a snapshot of another task?)");
    }
    Need(bytes);
    std::string_view v(in.data() + pos, bytes);
    pos += bytes;
    return v;
  }
  void Need(size_t n) const {
    if (pos + n > in.size()) throw std::invalid_argument("env snapshot: truncated");
  }
};

}  // namespace

std::string Env::Snapshot() const {
  std::string out(kSnapshotMagic, sizeof kSnapshotMagic);
  PutBytes(out, spec_.name.data(), spec_.name.size());
  Put(out, static_cast<int32_t>(episode_step_));
  Put(out, episode_return_);
  Put(out, data_->time);
  PutBytes(out, obs_.data(), obs_.size() * sizeof(double));
  PutBytes(out, action_.data(), action_.size() * sizeof(double));
  PutBytes(out, reset_qpos_.data(), reset_qpos_.size() * sizeof(double));
  PutBytes(out, reset_qvel_.data(), reset_qvel_.size() * sizeof(double));
  const std::string rng = rng_.State();
  PutBytes(out, rng.data(), rng.size());
  PutBytes(out, data_->buffer, static_cast<size_t>(data_->nbuffer));
  return out;
}

void Env::Restore(const std::string& snapshot) {
  Reader r{snapshot};
  r.Need(sizeof kSnapshotMagic);
  if (std::memcmp(snapshot.data(), kSnapshotMagic, sizeof kSnapshotMagic) != 0) {
    throw std::invalid_argument("env snapshot: not a bsac env snapshot (bad magic)");
  }
  r.pos = sizeof kSnapshotMagic;
  const std::string_view name = r.GetBytes(SIZE_MAX);
  if (name != spec_.name) {
    throw std::invalid_argument("env snapshot of " + std::string(name) + " cannot be restored into " +
                                spec_.name);
  }
  // Parse everything before changing anything.
  const auto step = r.Get<int32_t>();
  const auto ret = r.Get<double>();
  const auto time = r.Get<double>();
  const auto obs = r.GetBytes(obs_.size() * sizeof(double));
  const auto action = r.GetBytes(action_.size() * sizeof(double));
  const auto qpos = r.GetBytes(reset_qpos_.size() * sizeof(double));
  const auto qvel = r.GetBytes(reset_qvel_.size() * sizeof(double));
  const auto rng_text = r.GetBytes(SIZE_MAX);
  const auto buffer = r.GetBytes(static_cast<size_t>(data_->nbuffer));
  if (r.pos != snapshot.size()) throw std::invalid_argument("env snapshot: trailing bytes");
  Rng rng = rng_;
  rng.SetState(std::string(rng_text));  // throws for a damaged state, before any change
  rng_ = rng;
  episode_step_ = step;
  episode_return_ = ret;
  data_->time = time;
  std::memcpy(obs_.data(), obs.data(), obs.size());
  std::memcpy(action_.data(), action.data(), action.size());
  std::memcpy(reset_qpos_.data(), qpos.data(), qpos.size());
  std::memcpy(reset_qvel_.data(), qvel.data(), qvel.size());
  std::memcpy(data_->buffer, buffer.data(), buffer.size());
}

void Env::GetState(double* qpos, double* qvel) const {
  std::copy_n(data_->qpos, model_->nq, qpos);
  std::copy_n(data_->qvel, model_->nv, qvel);
}

void Env::GetResetState(double* qpos, double* qvel) const {
  std::copy(reset_qpos_.begin(), reset_qpos_.end(), qpos);
  std::copy(reset_qvel_.begin(), reset_qvel_.end(), qvel);
}

void Env::SetState(const double* qpos, const double* qvel) {
  std::copy_n(qpos, model_->nq, data_->qpos);
  std::copy_n(qvel, model_->nv, data_->qvel);
  mj_forward(model_.get(), data_);
}

void Env::Observe(float* obs) {
  Observe(model_.get(), data_, obs_.data());
  WriteObs(obs);
}

void Env::WriteObs(float* obs) const {
  for (std::size_t i = 0; i < obs_.size(); ++i) obs[i] = static_cast<float>(obs_[i]);
}

}  // namespace bsac::vecenv
