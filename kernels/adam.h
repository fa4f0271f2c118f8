// Adam over a flat parameter array (a ParamArena), with PyTorch's formula and optional
// gradient-norm clipping (torch.nn.utils.clip_grad_norm_):
//   m = b1 m + (1 - b1) g;  v = b2 v + (1 - b2) g^2;  t += 1
//   p -= (lr / (1 - b1^t)) m / (sqrt(v) / sqrt(1 - b2^t) + eps)
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "kernels/types.h"

namespace bsac::kernels {

// The elementwise part of one step over n values (kernels/adam_step.cc, one copy per
// instruction set): m, v and params updated in place from grad.
void AdamUpdate(float* params, const float* grad, float* m, float* v, int64_t n,
                const kernel_types::AdamCoefficients& c);

// Hyperparameters in double, as PyTorch holds them (Python floats): 1 - beta2 is then exactly
// 0.001 before it is rounded to float, not 1 - 0.999f.
struct AdamConfig {
  double lr = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double max_grad_norm = 0.0;  // 0: no clipping
};

class Adam {
 public:
  Adam() = default;
  Adam(int64_t size, AdamConfig config);

  // Runs fn over [0, n) split into ranges, possibly at once on several threads (the update is
  // elementwise, so the result does not depend on the split).
  using RangeRunner = std::function<void(int64_t n, const std::function<void(int64_t, int64_t)>& fn)>;

  // One step on params[size] with grad[size]. Clipping (if on) scales grad in place.
  // With clipping on, returns the gradient's global L2 norm before clipping; else 0 (the norm is
  // not computed). `run` (optional) spreads the elementwise part over threads.
  double Step(float* params, float* grad, const RangeRunner& run = {});

  // One step on the gradient that is the sum of parts[0..num_parts) (summed in order, in float:
  // grad = parts[0] + parts[1] + ...), the partial gradients of the batch's shards. The sum is
  // written to grad[size]; every part is zeroed as it is read, so that accumulating kernels can
  // start the next backward on it. With `target` (may be null), target networks follow the new
  // parameters in the same pass: target = (1 - tau) target + tau params (PolyakUpdate). Equal
  // bit for bit to summing, Step and PolyakUpdate one after the other, in one pass over the
  // arrays instead of three. With clipping on, the norm of the whole sum is needed first: then
  // the passes stay separate. Without clipping grad may be null: the sum then lives only block by
  // block, in L1 (with clipping null is refused). With clear_parts false the parts are left as
  // they are (several copies of the parameters stepping from the same parts:
  // algo/thread_copies.h).
  double StepSum(float* params, float* grad, float* const* parts, int num_parts, float* target,
                 float tau, const RangeRunner& run = {}, bool clear_parts = true);

  const AdamConfig& config() const { return config_; }
  // The learning rate of the next steps (schedules such as PPO's linear annealing).
  void set_lr(double lr) { config_.lr = lr; }
  int64_t step_count() const { return step_; }
  int64_t size() const { return static_cast<int64_t>(m_.size()); }
  // The moments, for checkpoints.
  std::vector<float>& first_moment() { return m_; }
  std::vector<float>& second_moment() { return v_; }
  const std::vector<float>& first_moment() const { return m_; }
  const std::vector<float>& second_moment() const { return v_; }
  void set_step_count(int64_t step) { step_ = step; }

 private:
  using Coefficients = kernel_types::AdamCoefficients;
  // Advances the step count and returns this step's coefficients.
  Coefficients NextCoefficients();

  AdamConfig config_;
  int64_t step_ = 0;
  std::vector<float> m_;
  std::vector<float> v_;
};

}  // namespace bsac::kernels
