// Critic networks: the twin soft Q functions Q1, Q2(s, a) (heads = 2), or the state value V(s)
// of the paper's variant (heads = 1, no action input). All heads are evaluated together.
//
// Data flow (B = batch, O = obs, A = actions, H = hidden, G = heads):
//   Z0[G*H x B] = W_state[G*H x O] obs^T + W_action[G*H x A] a + b0   (every head's first layer,
//                                                                      one GEMM for each input)
//   ReLU -> grouped (G) H x H layer -> ReLU -> grouped H -> 1 output -> q[G x B]
// Rows [g*H, (g+1)*H) of the fused first layer belong to head g.
#pragma once

#include <string>
#include <vector>

#include "algo/learner.h"
#include "kernels/param_arena.h"

namespace bsac::algo {

class Critic {
 public:
  struct Workspace {
    int batch = 0;
    // [G*H x B] each. The layers' outputs are activated in place (h = ReLU(z) over z), and
    // their gradients likewise (dh becomes dz): 4 buffers where separate ones took 7, a
    // smaller working set per shard.
    std::vector<float> h0, h1;          // activations of hidden layers 0 and 1
    std::vector<float> q;               // [G x B]: one row per head
    std::vector<float> dq;              // [G x B]
    std::vector<float> dh0, dh1;        // their gradients
    std::vector<float> daction;         // [A x B]
  };

  Critic() = default;
  // heads 2: twin Q critics over (obs, action); heads 1 with action_size 0: a state value.
  Critic(int obs_size, int action_size, int hidden, int heads = 2);

  // Parameter names under `prefix`: layer0/{state_weight,action_weight,bias}, layer1/bias,
  // out/bias (fused over heads) and <head>layer1/weight, <head>out/weight with <head> "q1/",
  // "q2/" for twin critics and "" for one head. A network without actions has no action_weight.
  void Declare(kernels::ParamArena& arena, const std::string& prefix) const;
  void Bind(const kernels::ParamArena& arena, const std::string& prefix);
  void Initialize(kernels::ParamArena& arena, uint64_t seed) const;
  void PrepareWorkspace(Workspace& ws, int batch) const;

  // q[G x B] for obs[B x O] (batch-major) and action[A x B] (feature-major, tanh space; null
  // without actions).
  void Forward(const float* params, const float* obs, const float* action, Workspace& ws) const;
  // From ws.dq: parameter gradients accumulate into grads (null: skip them, e.g. for the actor
  // loss), and with want_daction the gradient with respect to the action lands in ws.daction.
  void Backward(const float* params, float* grads, const float* obs, const float* action,
                bool want_daction, Workspace& ws) const;

  int hidden() const { return hidden_; }
  int heads() const { return heads_; }
  // "q1/", "q2/" or "" (one head): the per-head part of the parameter names.
  std::string HeadPrefix(int head) const;
  double ForwardFlopsPerSample() const;
  int obs_size() const { return obs_size_; }
  int action_size() const { return action_size_; }

  // The parameters of `arena` (declared under `prefix`) as readable tensors: twin critics
  // q<g>/layer0/weight [H, O + A] (the fused state and action weights' rows [g*H, (g+1)*H)),
  // biases sliced from the fused ones; one head: layer0/weight [H, O] and the rest directly.
  std::vector<NamedTensor> ReadableTensors(const kernels::ParamArena& arena,
                                           const std::string& prefix) const;
  // Attributes describing the network (relative to its group).
  std::vector<FileAttribute> Describe() const;

 private:
  int obs_size_ = 0, action_size_ = 0, hidden_ = 0, heads_ = 2;
  int64_t w_state_ = 0, w_action_ = 0, b0_ = 0, w1_ = 0, b1_ = 0, w_out_ = 0, b_out_ = 0;
};

}  // namespace bsac::algo
