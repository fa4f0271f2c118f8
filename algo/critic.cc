#include "algo/critic.h"

#include <cmath>
#include <stdexcept>

#include "kernels/activation.h"
#include "kernels/dense.h"
#include "kernels/rng.h"

namespace bsac::algo {

TwinCritic::TwinCritic(int obs_size, int action_size, int hidden)
    : obs_size_(obs_size), action_size_(action_size), hidden_(hidden) {
  if (hidden <= 0 || hidden % 16 != 0) {
    throw std::invalid_argument("critic hidden width must be a positive multiple of 16, got " +
                                std::to_string(hidden));
  }
}

void TwinCritic::Declare(kernels::ParamArena& arena, const std::string& prefix) const {
  const int h = hidden_;
  arena.Add(prefix + "layer0/state_weight", {2 * h, obs_size_});
  arena.Add(prefix + "layer0/action_weight", {2 * h, action_size_});
  arena.Add(prefix + "layer0/bias", {2 * h});
  arena.Add(prefix + "q1/layer1/weight", {h, h});
  arena.Add(prefix + "q2/layer1/weight", {h, h});
  arena.Add(prefix + "layer1/bias", {2 * h});
  arena.Add(prefix + "q1/out/weight", {1, h});
  arena.Add(prefix + "q2/out/weight", {1, h});
  arena.Add(prefix + "out/bias", {2});
}

void TwinCritic::Bind(const kernels::ParamArena& arena, const std::string& prefix) {
  const auto offset = [&](const std::string& name) {
    return arena.views()[arena.Find(prefix + name)].offset;
  };
  w_state_ = offset("layer0/state_weight");
  w_action_ = offset("layer0/action_weight");
  b0_ = offset("layer0/bias");
  w1_ = offset("q1/layer1/weight");
  b1_ = offset("layer1/bias");
  w_out_ = offset("q1/out/weight");
  b_out_ = offset("out/bias");
  if (offset("q2/layer1/weight") != w1_ + int64_t{hidden_} * hidden_ ||
      offset("q2/out/weight") != w_out_ + hidden_) {
    throw std::logic_error("critic: the two critics' layers are not contiguous");
  }
}

void TwinCritic::Initialize(kernels::ParamArena& arena, uint64_t seed) const {
  const int h = hidden_;
  for (int index = 0; index < static_cast<int>(arena.views().size()); ++index) {
    const int64_t off = arena.views()[index].offset;
    const int64_t size = arena.views()[index].size;
    int fan_in = 0;
    if (off == w_state_ || off == w_action_ || off == b0_) fan_in = obs_size_ + action_size_;
    if (off == w1_ || off == w1_ + int64_t{h} * h || off == b1_) fan_in = h;
    if (off == w_out_ || off == w_out_ + h || off == b_out_) fan_in = h;
    if (fan_in == 0) continue;
    const float bound = 1.0f / std::sqrt(static_cast<float>(fan_in));
    kernels::FillUniform(arena.Param(index), size, -bound, bound, seed, 2000 + index);
  }
}

void TwinCritic::PrepareWorkspace(Workspace& ws, int batch) const {
  const size_t b = static_cast<size_t>(batch), hh = 2 * size_t(hidden_);
  ws.batch = batch;
  for (auto* v : {&ws.z0, &ws.h0, &ws.z1, &ws.h1, &ws.dz0, &ws.dh, &ws.dz1}) v->assign(hh * b, 0.0f);
  ws.q.assign(2 * b, 0.0f);
  ws.dq.assign(2 * b, 0.0f);
  ws.daction.assign(size_t(action_size_) * b, 0.0f);
}

void TwinCritic::Forward(const float* params, const float* obs, const float* action,
                         Workspace& ws) const {
  const int b = ws.batch, h = hidden_;
  const int64_t n = 2 * int64_t{h} * b;
  kernels::StateProjectionForward(ws.z0.data(), params + w_state_, params + b0_, obs, 2 * h,
                                  obs_size_, b);
  kernels::DenseForward(ws.z0.data(), params + w_action_, nullptr, action, 2 * h, action_size_, b,
                        /*accumulate=*/true);
  kernels::ReluForward(ws.h0.data(), ws.z0.data(), n);
  kernels::DenseForwardGrouped(ws.z1.data(), params + w1_, params + b1_, ws.h0.data(), 2, h, h, b);
  kernels::ReluForward(ws.h1.data(), ws.z1.data(), n);
  kernels::DenseForwardGrouped(ws.q.data(), params + w_out_, params + b_out_, ws.h1.data(), 2, 1,
                               h, b);
}

void TwinCritic::Backward(const float* params, float* grads, const float* obs,
                          const float* action, bool want_daction, Workspace& ws) const {
  const int b = ws.batch, h = hidden_;
  const int64_t n = 2 * int64_t{h} * b;
  const int64_t hb = int64_t{h} * b;
  for (int g = 0; g < 2; ++g) {
    // dh1 = w_out^T dq; parameter gradients only when asked for.
    if (grads != nullptr) {
      kernels::DenseBackward(ws.dh.data() + g * hb, grads + w_out_ + g * h, grads + b_out_ + g,
                             ws.dq.data() + g * b, params + w_out_ + g * h, ws.h1.data() + g * hb,
                             1, h, b);
    } else {
      kernels::DenseBackwardInput(ws.dh.data() + g * hb, ws.dq.data() + g * b,
                                  params + w_out_ + g * h, 1, h, b);
    }
  }
  kernels::ReluBackward(ws.dz1.data(), ws.dh.data(), ws.h1.data(), n);
  if (grads != nullptr) {
    kernels::DenseBackwardGrouped(ws.dh.data(), grads + w1_, grads + b1_, ws.dz1.data(),
                                  params + w1_, ws.h0.data(), 2, h, h, b);
  } else {
    for (int g = 0; g < 2; ++g) {
      kernels::DenseBackwardInput(ws.dh.data() + g * hb, ws.dz1.data() + g * hb,
                                  params + w1_ + int64_t{g} * h * h, h, h, b);
    }
  }
  kernels::ReluBackward(ws.dz0.data(), ws.dh.data(), ws.h0.data(), n);
  if (grads != nullptr) {
    kernels::StateProjectionBackward(grads + w_state_, grads + b0_, ws.dz0.data(), obs, 2 * h,
                                     obs_size_, b);
    kernels::DenseBackward(want_daction ? ws.daction.data() : nullptr, grads + w_action_, nullptr,
                           ws.dz0.data(), params + w_action_, action, 2 * h, action_size_, b);
  } else if (want_daction) {
    kernels::DenseBackwardInput(ws.daction.data(), ws.dz0.data(), params + w_action_, 2 * h,
                                action_size_, b);
  }
}

double TwinCritic::ForwardFlopsPerSample() const {
  const double h = hidden_;
  return 2 * 2 * (h * (obs_size_ + action_size_) + h * h + h);
}

}  // namespace bsac::algo
