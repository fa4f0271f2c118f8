// Twin Q critics Q1, Q2(s, a), evaluated together.
//
// Data flow (B = batch, O = obs, A = actions, H = hidden):
//   Z0[2H x B] = W_state[2H x O] obs^T + W_action[2H x A] a + b0   (both critics' first layer,
//                                                                  one GEMM for each input)
//   ReLU -> grouped (G = 2) H x H layer -> ReLU -> grouped H -> 1 output -> q[2 x B]
// Rows [0, H) of the fused first layer belong to Q1, rows [H, 2H) to Q2.
#pragma once

#include <string>
#include <vector>

#include "kernels/param_arena.h"

namespace bsac::algo {

class TwinCritic {
 public:
  struct Workspace {
    int batch = 0;
    std::vector<float> z0, h0, z1, h1;  // [2H x B]
    std::vector<float> q;               // [2 x B]: q1 row, then q2 row
    std::vector<float> dq;              // [2 x B]
    std::vector<float> dz0, dh, dz1;    // [2H x B]
    std::vector<float> daction;         // [A x B]
  };

  TwinCritic() = default;
  TwinCritic(int obs_size, int action_size, int hidden);

  void Declare(kernels::ParamArena& arena, const std::string& prefix) const;
  void Bind(const kernels::ParamArena& arena, const std::string& prefix);
  void Initialize(kernels::ParamArena& arena, uint64_t seed) const;
  void PrepareWorkspace(Workspace& ws, int batch) const;

  // q[2 x B] for obs[B x O] (batch-major) and action[A x B] (feature-major, tanh space).
  void Forward(const float* params, const float* obs, const float* action, Workspace& ws) const;
  // From ws.dq: parameter gradients accumulate into grads (null: skip them, e.g. for the actor
  // loss), and with want_daction the gradient with respect to the action lands in ws.daction.
  void Backward(const float* params, float* grads, const float* obs, const float* action,
                bool want_daction, Workspace& ws) const;

  int hidden() const { return hidden_; }
  double ForwardFlopsPerSample() const;

 private:
  int obs_size_ = 0, action_size_ = 0, hidden_ = 0;
  int64_t w_state_ = 0, w_action_ = 0, b0_ = 0, w1_ = 0, b1_ = 0, w_out_ = 0, b_out_ = 0;
};

}  // namespace bsac::algo
