// A multilayer perceptron with two tanh hidden layers: PPO's policy mean and value networks, as
// in CleanRL and Stable-Baselines3.
//
//   out[N x B] = W2 tanh(W1 tanh(W0 x + b0) + b1) + b2,   x batch-major [B x I]
//
// Activations are feature-major [F x B] as everywhere in kernels/dense.h; the first layer reads
// the batch-major inputs as they are (kernels::StateProjectionForward).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "kernels/param_arena.h"

namespace bsac::algo {

class TanhMlp {
 public:
  struct Workspace {
    int batch = 0;
    std::vector<float> h0, h1;   // [H x B] tanh activations
    std::vector<float> out;      // [N x B]
    std::vector<float> dout;     // [N x B], set by the caller before Backward
    std::vector<float> dh0, dh1; // [H x B]
  };

  TanhMlp() = default;
  TanhMlp(int inputs, int hidden, int outputs);

  // Parameters under `prefix`: layer0/weight [H, I], layer0/bias [H], layer1/weight [H, H],
  // layer1/bias [H], out/weight [N, H], out/bias [N].
  void Declare(kernels::ParamArena& arena, const std::string& prefix) const;
  void Bind(const kernels::ParamArena& arena, const std::string& prefix);
  // Orthogonal weights (torch.nn.init.orthogonal_) scaled by sqrt(2) in the hidden layers and by
  // out_gain in the output layer, zero biases: CleanRL's layer_init. Draws from (seed, stream).
  void Initialize(kernels::ParamArena& arena, uint64_t seed, uint64_t stream,
                  double out_gain) const;
  void PrepareWorkspace(Workspace& ws, int batch) const;

  // ws.out for x[B x I], B = ws.batch.
  void Forward(const float* params, const float* x, Workspace& ws) const;
  // From ws.dout (after Forward on the same x): parameter gradients accumulate into grads.
  void Backward(const float* params, float* grads, const float* x, Workspace& ws) const;

  int inputs() const { return inputs_; }
  int hidden() const { return hidden_; }
  int outputs() const { return outputs_; }
  double ForwardFlopsPerSample() const;

  // The tensors of `arena` declared under `prefix`, by their names without it.
  static std::vector<NamedTensor> ReadableTensors(const kernels::ParamArena& arena,
                                                  const std::string& prefix);
  // Attributes of the layer groups (relative to the network's group).
  std::vector<FileAttribute> Describe() const;

 private:
  int inputs_ = 0, hidden_ = 0, outputs_ = 0;
  int64_t w0_ = 0, b0_ = 0, w1_ = 0, b1_ = 0, w2_ = 0, b2_ = 0;
};

// rows x cols values, row-major, of an orthogonal matrix times gain as
// torch.nn.init.orthogonal_ makes it: the Q of the QR decomposition of a standard normal matrix
// (transposed when rows < cols), its columns' signs fixed by R's diagonal.
std::vector<float> OrthogonalMatrix(int rows, int cols, double gain, uint64_t seed,
                                    uint64_t stream);

}  // namespace bsac::algo
