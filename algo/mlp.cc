#include "algo/mlp.h"

#include <Eigen/QR>

#include <cmath>
#include <stdexcept>

#include "kernels/activation.h"
#include "kernels/dense.h"
#include "kernels/rng.h"

namespace bsac::algo {

TanhMlp::TanhMlp(int inputs, int hidden, int outputs)
    : inputs_(inputs), hidden_(hidden), outputs_(outputs) {
  if (inputs <= 0 || hidden <= 0 || outputs <= 0) {
    throw std::invalid_argument("TanhMlp: sizes must be positive");
  }
}

void TanhMlp::Declare(kernels::ParamArena& arena, const std::string& prefix) const {
  arena.Add(prefix + "layer0/weight", {hidden_, inputs_});
  arena.Add(prefix + "layer0/bias", {hidden_});
  arena.Add(prefix + "layer1/weight", {hidden_, hidden_});
  arena.Add(prefix + "layer1/bias", {hidden_});
  arena.Add(prefix + "out/weight", {outputs_, hidden_});
  arena.Add(prefix + "out/bias", {outputs_});
}

void TanhMlp::Bind(const kernels::ParamArena& arena, const std::string& prefix) {
  const auto at = [&](const char* name) { return arena.views()[arena.Find(prefix + name)].offset; };
  w0_ = at("layer0/weight");
  b0_ = at("layer0/bias");
  w1_ = at("layer1/weight");
  b1_ = at("layer1/bias");
  w2_ = at("out/weight");
  b2_ = at("out/bias");
}

std::vector<float> OrthogonalMatrix(int rows, int cols, double gain, uint64_t seed,
                                    uint64_t stream) {
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Matrix a(rows, cols);
  kernels::RandomStream rng(seed, stream);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) a(i, j) = rng.Normal();
  }
  const bool wide = rows < cols;
  if (wide) a.transposeInPlace();  // tall: m >= n
  const Eigen::Index m = a.rows(), n = a.cols();
  const Eigen::HouseholderQR<Matrix> qr(a);
  Matrix q = qr.householderQ() * Matrix::Identity(m, n);
  const Matrix r = qr.matrixQR();
  for (Eigen::Index j = 0; j < n; ++j) {
    if (r(j, j) < 0) q.col(j) *= -1.0;  // the sign convention of torch.linalg.qr's R diagonal
  }
  if (wide) q.transposeInPlace();
  std::vector<float> out(size_t(rows) * cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) out[size_t(i) * cols + j] = static_cast<float>(gain * q(i, j));
  }
  return out;
}

void TanhMlp::Initialize(kernels::ParamArena& arena, uint64_t seed, uint64_t stream,
                         double out_gain) const {
  const double hidden_gain = std::sqrt(2.0);
  const struct {
    int64_t w, b;
    int rows, cols;
    double gain;
  } layers[] = {{w0_, b0_, hidden_, inputs_, hidden_gain},
                {w1_, b1_, hidden_, hidden_, hidden_gain},
                {w2_, b2_, outputs_, hidden_, out_gain}};
  for (int l = 0; l < 3; ++l) {
    const auto& L = layers[l];
    const std::vector<float> w = OrthogonalMatrix(L.rows, L.cols, L.gain, seed, stream + l);
    std::copy(w.begin(), w.end(), arena.data() + L.w);
    std::fill_n(arena.data() + L.b, L.rows, 0.0f);
  }
}

void TanhMlp::PrepareWorkspace(Workspace& ws, int batch) const {
  ws.batch = batch;
  const size_t hb = size_t(hidden_) * batch, nb = size_t(outputs_) * batch;
  ws.h0.assign(hb, 0.0f);
  ws.h1.assign(hb, 0.0f);
  ws.dh0.assign(hb, 0.0f);
  ws.dh1.assign(hb, 0.0f);
  ws.out.assign(nb, 0.0f);
  ws.dout.assign(nb, 0.0f);
}

void TanhMlp::Forward(const float* p, const float* x, Workspace& ws) const {
  const int b = ws.batch, h = hidden_;
  kernels::StateProjectionForward(ws.h0.data(), p + w0_, p + b0_, x, h, inputs_, b);
  kernels::TanhForward(ws.h0.data(), ws.h0.data(), int64_t{h} * b);
  kernels::DenseForward(ws.h1.data(), p + w1_, p + b1_, ws.h0.data(), h, h, b);
  kernels::TanhForward(ws.h1.data(), ws.h1.data(), int64_t{h} * b);
  kernels::DenseForward(ws.out.data(), p + w2_, p + b2_, ws.h1.data(), outputs_, h, b);
}

void TanhMlp::Backward(const float* p, float* g, const float* x, Workspace& ws) const {
  const int b = ws.batch, h = hidden_;
  kernels::DenseBackward(ws.dh1.data(), g + w2_, g + b2_, ws.dout.data(), p + w2_, ws.h1.data(),
                         outputs_, h, b);
  kernels::TanhBackward(ws.dh1.data(), ws.dh1.data(), ws.h1.data(), int64_t{h} * b);
  kernels::DenseBackward(ws.dh0.data(), g + w1_, g + b1_, ws.dh1.data(), p + w1_, ws.h0.data(),
                         h, h, b);
  kernels::TanhBackward(ws.dh0.data(), ws.dh0.data(), ws.h0.data(), int64_t{h} * b);
  kernels::StateProjectionBackward(g + w0_, g + b0_, ws.dh0.data(), x, h, inputs_, b);
}

double TanhMlp::ForwardFlopsPerSample() const {
  return 2.0 * (double(hidden_) * inputs_ + double(hidden_) * hidden_ + double(outputs_) * hidden_);
}

std::vector<NamedTensor> TanhMlp::ReadableTensors(const kernels::ParamArena& arena,
                                                  const std::string& prefix) {
  std::vector<NamedTensor> out;
  for (const auto& v : arena.views()) {
    if (v.name.rfind(prefix, 0) != 0) continue;
    NamedTensor t;
    t.path = v.name.substr(prefix.size());
    t.shape.assign(v.shape.begin(), v.shape.end());
    t.pieces.push_back({v.offset, 0, v.size});
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<FileAttribute> TanhMlp::Describe() const {
  return {{"layer0", "activation", std::string("tanh")},
          {"layer0", "inputs",
           std::vector<std::string>{"normalised obs[0:" + std::to_string(inputs_) + "]"}},
          {"layer1", "activation", std::string("tanh")},
          {"out", "activation", std::string("none")}};
}

}  // namespace bsac::algo
