// Kernels benchmark: GFLOP/s of every dense kernel at the paper's shapes, against the core's FMA
// peak measured in the same process, plus the batch-1 latency of whole DAG actors.
//
// Every row reports user counters GFLOPS (declared flop count / CPU time) and peak_frac
// (GFLOPS / the FMA peak measured at startup), and is labelled with OpenBLAS's core name.
// items_per_second counts batch columns (samples). Each kernel is checked once against its
// ...Reference twin at the benchmarked shape before timing; a mismatch aborts the row with
// SkipWithError. Inputs are prepared outside the timed loop.
//
// Layout is feature-major as in kernels/dense.h: activations [F x B], Y = W X + b.

#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "kernels/activation.h"
#include "kernels/aligned.h"
#include "kernels/dense.h"
#include "kernels/fma_peak.h"
#include "kernels/isa.h"
#include "kernels/gemm.h"
#include "kernels/tanh_gaussian.h"

namespace bsac::kernels {
namespace {

constexpr int kHidden = 256;  // H: hidden width of every network in the paper.

// The FMA peak loop lives in kernels/fma_peak.h (shared with update_bench and `bsac bench`).
double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The ruler of peak_frac: the highest FMA peak reading so far (32 trials at startup, 4 after
// every run of a row). A startup reading taken while the shared host was busy would otherwise
// inflate every peak_frac of the run.
double g_peak_gflops = 0.0;

void RefreshPeak() {
  constexpr int64_t kIterations = int64_t{1} << 21;  // short: 4 readings follow every row
  for (int t = 0; t < 4; ++t) {
    const double start = ProcessCpuSeconds();
    FmaChains(kIterations);
    const double seconds = ProcessCpuSeconds() - start;
    g_peak_gflops =
        std::max(g_peak_gflops, FmaFlopsPerIteration() * kIterations / seconds * 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------
// Shared helpers.

// 64-byte aligned storage, as ParamArena gives every view: vector loads never split lines.
using Floats = kernels::AlignedFloats;

Floats Random(int64_t n, uint32_t seed, float lo = -1.0f, float hi = 1.0f) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  Floats v(static_cast<size_t>(n));
  for (float& x : v) x = dist(gen);
  return v;
}

// max |got - want| / max |want| within 1e-5 sqrt(reduction length): catches any layout or
// indexing error (O(1)) while allowing float rounding of long sums.
bool Matches(const Floats& got, const Floats& want, int reduction, const char* what,
             std::string* why) {
  double worst = 0.0, scale = 1e-30;
  for (size_t i = 0; i < want.size(); ++i) {
    worst = std::max(worst, std::abs(double{got[i]} - want[i]));
    scale = std::max(scale, std::abs(double{want[i]}));
  }
  const double tol = 1e-5 * std::sqrt(static_cast<double>(std::max(reduction, 1)));
  if (worst / scale <= tol && std::isfinite(worst)) return true;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s differs from reference: max err %.3g of scale %.3g", what,
                worst, scale);
  *why = buf;
  return false;
}

std::string g_row;  // Name of the row being run (State has no name() in Benchmark 1.7).

// Each benchmark function runs several times (iteration-count search); check only once.
bool FirstRun(const std::string& key) {
  static std::set<std::string> seen;
  return seen.insert(key).second;
}

// Counters of one row: `flops` per iteration, `samples` batch columns per iteration.
void Report(benchmark::State& state, double flops, int64_t samples) {
  RefreshPeak();
  state.counters["peak_gflops"] = g_peak_gflops;
  const auto iters = static_cast<double>(state.iterations());
  state.counters["GFLOPS"] = benchmark::Counter(flops * iters * 1e-9, benchmark::Counter::kIsRate);
  state.counters["peak_frac"] =
      benchmark::Counter(flops * iters * 1e-9 / g_peak_gflops, benchmark::Counter::kIsRate);
  state.SetItemsProcessed(state.iterations() * samples);
  state.SetLabel(BlasCoreName());
}

// ---------------------------------------------------------------------------------------------
// Dense layer: y[N x B] = W[N x K] x[K x B] + b.  Forward flops 2NKB.
void BM_DenseForward(benchmark::State& state, int n, int k, int batch) {
  const auto w = Random(int64_t{n} * k, 1), b = Random(n, 2), x = Random(int64_t{k} * batch, 3);
  Floats y(size_t(n) * batch), y_ref(y.size());
  if (FirstRun(g_row)) {
    DenseForward(y.data(), w.data(), b.data(), x.data(), n, k, batch);
    DenseForwardReference(y_ref.data(), w.data(), b.data(), x.data(), n, k, batch);
    std::string why;
    if (!Matches(y, y_ref, k, "y", &why)) return state.SkipWithError(why.c_str());
  }
  for (auto _ : state) {
    DenseForward(y.data(), w.data(), b.data(), x.data(), n, k, batch);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  Report(state, 2.0 * n * k * batch, batch);
}

// The same product at batch 1 with the weights column-major (wt = W^T): y[N] = wt^T x + b.
void BM_DenseForwardColumns(benchmark::State& state, int n, int k) {
  const auto w = Random(int64_t{n} * k, 1), b = Random(n, 2), x = Random(k, 3);
  Floats wt(w.size()), y(n), y_ref(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) wt[size_t(j) * n + i] = w[size_t(i) * k + j];
  }
  if (FirstRun(g_row)) {
    DenseForwardColumns(y.data(), wt.data(), n, b.data(), x.data(), n, k);
    DenseForwardReference(y_ref.data(), w.data(), b.data(), x.data(), n, k, 1);
    std::string why;
    if (!Matches(y, y_ref, k, "y", &why)) return state.SkipWithError(why.c_str());
  }
  for (auto _ : state) {
    DenseForwardColumns(y.data(), wt.data(), n, b.data(), x.data(), n, k);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  Report(state, 2.0 * n * k, 1);
}

// dx[K x B] = W^T dy, dW[N x K] += dy x^T, db += row sums of dy.  Flops 4NKB (2NKB without dx).
void BM_DenseBackward(benchmark::State& state, int n, int k, int batch, bool with_dx) {
  const auto w = Random(int64_t{n} * k, 1), x = Random(int64_t{k} * batch, 3),
             dy = Random(int64_t{n} * batch, 4);
  auto dw = Random(int64_t{n} * k, 5), db = Random(n, 6);
  Floats dx(size_t(k) * batch), dx_ref(dx.size());
  float* dx_ptr = with_dx ? dx.data() : nullptr;
  if (FirstRun(g_row)) {
    auto dw_ref = dw, db_ref = db;
    DenseBackward(dx_ptr, dw.data(), db.data(), dy.data(), w.data(), x.data(), n, k, batch);
    DenseBackwardReference(with_dx ? dx_ref.data() : nullptr, dw_ref.data(), db_ref.data(),
                           dy.data(), w.data(), x.data(), n, k, batch);
    std::string why;
    if ((with_dx && !Matches(dx, dx_ref, n, "dx", &why)) ||
        !Matches(dw, dw_ref, batch, "dw", &why) || !Matches(db, db_ref, batch, "db", &why)) {
      return state.SkipWithError(why.c_str());
    }
  }
  for (auto _ : state) {
    DenseBackward(dx_ptr, dw.data(), db.data(), dy.data(), w.data(), x.data(), n, k, batch);
    benchmark::DoNotOptimize(dw.data());
    benchmark::ClobberMemory();
  }
  Report(state, (with_dx ? 4.0 : 2.0) * n * k * batch, batch);
}

// Fused state projection of m nodes: y[M x B] = W[M x O] obs^T + b, obs batch-major [B x O],
// M = m * H.  Forward flops 2MOB; backward (dW += dy obs, db) 2MOB.
void BM_StateProjectionForward(benchmark::State& state, int nodes, int o, int batch) {
  const int m = nodes * kHidden;
  const auto w = Random(int64_t{m} * o, 1), b = Random(m, 2), obs = Random(int64_t{batch} * o, 3);
  Floats y(size_t(m) * batch), y_ref(y.size());
  if (FirstRun(g_row)) {
    StateProjectionForward(y.data(), w.data(), b.data(), obs.data(), m, o, batch);
    StateProjectionForwardReference(y_ref.data(), w.data(), b.data(), obs.data(), m, o, batch);
    std::string why;
    if (!Matches(y, y_ref, o, "y", &why)) return state.SkipWithError(why.c_str());
  }
  for (auto _ : state) {
    StateProjectionForward(y.data(), w.data(), b.data(), obs.data(), m, o, batch);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  Report(state, 2.0 * m * o * batch, batch);
}

void BM_StateProjectionBackward(benchmark::State& state, int nodes, int o, int batch) {
  const int m = nodes * kHidden;
  const auto obs = Random(int64_t{batch} * o, 3), dy = Random(int64_t{m} * batch, 4);
  auto dw = Random(int64_t{m} * o, 5), db = Random(m, 6);
  if (FirstRun(g_row)) {
    auto dw_ref = dw, db_ref = db;
    StateProjectionBackward(dw.data(), db.data(), dy.data(), obs.data(), m, o, batch);
    StateProjectionBackwardReference(dw_ref.data(), db_ref.data(), dy.data(), obs.data(), m, o,
                                     batch);
    std::string why;
    if (!Matches(dw, dw_ref, batch, "dw", &why) || !Matches(db, db_ref, batch, "db", &why)) {
      return state.SkipWithError(why.c_str());
    }
  }
  for (auto _ : state) {
    StateProjectionBackward(dw.data(), db.data(), dy.data(), obs.data(), m, o, batch);
    benchmark::DoNotOptimize(dw.data());
    benchmark::ClobberMemory();
  }
  Report(state, 2.0 * m * o * batch, batch);
}

// G same-shaped layers in one call: y[G x N x B], W[G x N x K], x[G x K x B].
// Forward flops 2GNKB; backward (dx, dW, db) 4GNKB.
void BM_DenseForwardGrouped(benchmark::State& state, int groups, int n, int k, int batch) {
  const auto w = Random(int64_t{groups} * n * k, 1), b = Random(int64_t{groups} * n, 2),
             x = Random(int64_t{groups} * k * batch, 3);
  Floats y(size_t(groups) * n * batch), y_ref(y.size());
  if (FirstRun(g_row)) {
    DenseForwardGrouped(y.data(), w.data(), b.data(), x.data(), groups, n, k, batch);
    for (int g = 0; g < groups; ++g) {
      DenseForwardReference(y_ref.data() + size_t(g) * n * batch, w.data() + size_t(g) * n * k,
                            b.data() + size_t(g) * n, x.data() + size_t(g) * k * batch, n, k,
                            batch);
    }
    std::string why;
    if (!Matches(y, y_ref, k, "y", &why)) return state.SkipWithError(why.c_str());
  }
  for (auto _ : state) {
    DenseForwardGrouped(y.data(), w.data(), b.data(), x.data(), groups, n, k, batch);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  Report(state, 2.0 * groups * n * k * batch, batch);
}

void BM_DenseBackwardGrouped(benchmark::State& state, int groups, int n, int k, int batch) {
  const auto w = Random(int64_t{groups} * n * k, 1), x = Random(int64_t{groups} * k * batch, 3),
             dy = Random(int64_t{groups} * n * batch, 4);
  auto dw = Random(int64_t{groups} * n * k, 5), db = Random(int64_t{groups} * n, 6);
  Floats dx(size_t(groups) * k * batch), dx_ref(dx.size());
  if (FirstRun(g_row)) {
    auto dw_ref = dw, db_ref = db;
    DenseBackwardGrouped(dx.data(), dw.data(), db.data(), dy.data(), w.data(), x.data(), groups, n,
                         k, batch);
    for (int g = 0; g < groups; ++g) {
      DenseBackwardReference(dx_ref.data() + size_t(g) * k * batch,
                             dw_ref.data() + size_t(g) * n * k, db_ref.data() + size_t(g) * n,
                             dy.data() + size_t(g) * n * batch, w.data() + size_t(g) * n * k,
                             x.data() + size_t(g) * k * batch, n, k, batch);
    }
    std::string why;
    if (!Matches(dx, dx_ref, n, "dx", &why) || !Matches(dw, dw_ref, batch, "dw", &why) ||
        !Matches(db, db_ref, batch, "db", &why)) {
      return state.SkipWithError(why.c_str());
    }
  }
  for (auto _ : state) {
    DenseBackwardGrouped(dx.data(), dw.data(), db.data(), dy.data(), w.data(), x.data(), groups, n,
                         k, batch);
    benchmark::DoNotOptimize(dw.data());
    benchmark::ClobberMemory();
  }
  Report(state, 4.0 * groups * n * k * batch, batch);
}

// ---------------------------------------------------------------------------------------------
// Tanh-Gaussian head over [A x B]. Element-wise and transcendental-bound: GFLOPS uses a nominal
// count per element (each exp/tanh/log1p counted as one op): forward 20, backward 12. Its
// peak_frac is therefore not comparable with the GEMM rows.
constexpr double kTanhGaussianForwardOps = 20.0;
constexpr double kTanhGaussianBackwardOps = 12.0;

struct HeadInputs {
  Floats mean, log_std, noise;
};
HeadInputs MakeHeadInputs(int a, int batch) {
  const int64_t n = int64_t{a} * batch;
  return {Random(n, 11), Random(n, 12, -3.0f, 1.0f), Random(n, 13, -2.0f, 2.0f)};
}

bool CheckTanhGaussianForward(const HeadInputs& in, int a, int batch, std::string* why) {
  const size_t n = size_t(a) * batch;
  Floats act(n), pre(n), lp(static_cast<size_t>(batch));
  TanhGaussianForward(act.data(), pre.data(), lp.data(), in.mean.data(), in.log_std.data(),
                      in.noise.data(), a, batch);
  std::vector<double> m(in.mean.begin(), in.mean.end()), l(in.log_std.begin(), in.log_std.end()),
      e(in.noise.begin(), in.noise.end()), act_ref(n), lp_ref(static_cast<size_t>(batch));
  TanhGaussianForwardReference(act_ref.data(), lp_ref.data(), m.data(), l.data(), e.data(), a,
                               batch);
  Floats act_f(act_ref.begin(), act_ref.end()), lp_f(lp_ref.begin(), lp_ref.end());
  return Matches(act, act_f, 1, "action", why) && Matches(lp, lp_f, a * 4, "log_prob", why);
}

// Backward has no reference twin: check it by central differences of the double reference of
// L = sum(daction * action) + sum(dlog_prob * log_prob) at a few elements.
bool CheckTanhGaussianBackward(const HeadInputs& in, int a, int batch, std::string* why) {
  const size_t n = size_t(a) * batch;
  const auto daction = Random(int64_t(n), 21), dlog_prob = Random(batch, 22);
  Floats act(n), pre(n), dmean(n), dlog_std(n);
  TanhGaussianForward(act.data(), pre.data(), nullptr, in.mean.data(), in.log_std.data(),
                      in.noise.data(), a, batch);
  TanhGaussianBackward(dmean.data(), dlog_std.data(), daction.data(), dlog_prob.data(), act.data(),
                       in.log_std.data(), in.noise.data(), a, batch);
  std::vector<double> m(in.mean.begin(), in.mean.end()), l(in.log_std.begin(), in.log_std.end()),
      e(in.noise.begin(), in.noise.end()), act_d(n), lp_d(static_cast<size_t>(batch));
  auto loss = [&] {
    TanhGaussianForwardReference(act_d.data(), lp_d.data(), m.data(), l.data(), e.data(), a, batch);
    double s = 0.0;
    for (size_t i = 0; i < n; ++i) s += daction[i] * act_d[i];
    for (int b = 0; b < batch; ++b) s += dlog_prob[size_t(b)] * lp_d[size_t(b)];
    return s;
  };
  constexpr double kStep = 1e-6;
  const size_t stride = std::max<size_t>(1, n / 7);
  for (size_t i = 0; i < n; i += stride) {
    for (auto [param, grad, name] :
         {std::tuple{&m, &dmean, "dmean"}, std::tuple{&l, &dlog_std, "dlog_std"}}) {
      const double saved = (*param)[i];
      (*param)[i] = saved + kStep;
      const double up = loss();
      (*param)[i] = saved - kStep;
      const double down = loss();
      (*param)[i] = saved;
      const double fd = (up - down) / (2 * kStep);
      if (std::abs(fd - (*grad)[i]) > 1e-4 * (1.0 + std::abs(fd))) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s[%zu] = %.6g, central difference %.6g", name, i,
                      double{(*grad)[i]}, fd);
        *why = buf;
        return false;
      }
    }
  }
  return true;
}

void BM_TanhGaussianForward(benchmark::State& state, int a, int batch) {
  const HeadInputs in = MakeHeadInputs(a, batch);
  Floats act(size_t(a) * batch), pre(act.size()), lp(static_cast<size_t>(batch));
  if (FirstRun(g_row)) {
    std::string why;
    if (!CheckTanhGaussianForward(in, a, batch, &why)) return state.SkipWithError(why.c_str());
  }
  for (auto _ : state) {
    TanhGaussianForward(act.data(), pre.data(), lp.data(), in.mean.data(), in.log_std.data(),
                        in.noise.data(), a, batch);
    benchmark::DoNotOptimize(act.data());
    benchmark::ClobberMemory();
  }
  Report(state, kTanhGaussianForwardOps * a * batch, batch);
}

void BM_TanhGaussianBackward(benchmark::State& state, int a, int batch) {
  const HeadInputs in = MakeHeadInputs(a, batch);
  const size_t n = size_t(a) * batch;
  const auto daction = Random(int64_t(n), 21), dlog_prob = Random(batch, 22);
  Floats act(n), pre(n), dmean(n), dlog_std(n);
  TanhGaussianForward(act.data(), pre.data(), nullptr, in.mean.data(), in.log_std.data(),
                      in.noise.data(), a, batch);
  if (FirstRun(g_row)) {
    std::string why;
    if (!CheckTanhGaussianBackward(in, a, batch, &why)) return state.SkipWithError(why.c_str());
  }
  for (auto _ : state) {
    TanhGaussianBackward(dmean.data(), dlog_std.data(), daction.data(), dlog_prob.data(),
                         act.data(), in.log_std.data(), in.noise.data(), a, batch);
    benchmark::DoNotOptimize(dmean.data());
    benchmark::ClobberMemory();
  }
  Report(state, kTanhGaussianBackwardOps * a * batch, batch);
}

// ---------------------------------------------------------------------------------------------
// Whole DAG actor forward, deterministic (acting), composed from the kernels.
// Node i: h1 = [fused projection slice i] + Wpa_i a_parent;  h1 = relu(h1);
//         h2 = relu(W2_i h1 + b2_i)  (nodes of one depth in one DenseForwardGrouped);
//         head = W3_i h2 + b3_i [2 A_i x B];  a_i = tanh(mean_i).
// Flops: 2 m H O + sum 2 H K_i + m 2 H H + sum 2 (2 A_i) H.
struct ActorSpec {
  int obs;
  std::vector<int> actions;  // A_i, nodes in topological order.
  std::vector<int> parent;   // -1 for a root; one parent per node suffices for both specs.
};

// hopper-3p: 3 one-action nodes in a chain.
const ActorSpec kHopper3p{11, {1, 1, 1}, {-1, 0, 1}};
// humanoid-5p: abdomen (3 actions) root; 4 limbs (4, 4, 3, 3 actions) with parent abdomen.
const ActorSpec kHumanoid5p{376, {3, 4, 4, 3, 3}, {-1, 0, 0, 0, 0}};

class Actor {
 public:
  Actor(const ActorSpec& spec, int batch) : spec_(spec), batch_(batch) {
    const int m = Nodes(), h = kHidden;
    int pa_size = 0, head_size = 0, act_size = 0;
    for (int i = 0; i < m; ++i) {
      pa_offset_.push_back(pa_size);
      head_offset_.push_back(head_size);
      act_offset_.push_back(act_size);
      pa_size += h * ParentActions(i);
      head_size += 2 * spec.actions[size_t(i)];
      act_size += spec.actions[size_t(i)];
    }
    // Weights ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)), as PyTorch's default.
    const float s_in = 1.0f / std::sqrt(float(spec.obs + 4)), s_h = 1.0f / std::sqrt(float(h));
    w_proj_ = Random(int64_t{m} * h * spec.obs, 31, -s_in, s_in);
    b_proj_ = Random(int64_t{m} * h, 32, -s_in, s_in);
    w_pa_ = Random(std::max(pa_size, 1), 33, -s_in, s_in);
    w2_ = Random(int64_t{m} * h * h, 34, -s_h, s_h);
    b2_ = Random(int64_t{m} * h, 35, -s_h, s_h);
    w3_ = Random(int64_t{head_size} * h, 36, -s_h, s_h);
    b3_ = Random(head_size, 37, -s_h, s_h);
    obs_ = Random(int64_t{batch} * spec.obs, 38, -2.0f, 2.0f);
    h1_.resize(size_t(m) * h * batch);
    h2_.resize(h1_.size());
    head_.resize(size_t(head_size) * batch);
    pre_.resize(size_t(act_size) * batch);
    action_.resize(pre_.size());
    // Runs of consecutive nodes with the same parent (hence the same depth): one call each.
    for (int i = 0; i < m;) {
      int j = i + 1;
      while (j < m && spec.parent[size_t(j)] == spec.parent[size_t(i)]) ++j;
      runs_.push_back({i, j - i});
      i = j;
    }
  }

  int Nodes() const { return int(spec_.actions.size()); }
  int ParentActions(int i) const {
    const int p = spec_.parent[size_t(i)];
    return p < 0 ? 0 : spec_.actions[size_t(p)];
  }
  double Flops() const {
    const double h = kHidden, b = batch_;
    double f = 2.0 * Nodes() * h * spec_.obs * b + Nodes() * 2.0 * h * h * b;
    for (int i = 0; i < Nodes(); ++i) {
      f += 2.0 * h * ParentActions(i) * b + 2.0 * (2 * spec_.actions[size_t(i)]) * h * b;
    }
    return f;
  }
  const Floats& action() const { return action_; }

  // The acting forward. With `reference`, the same composition from the ...Reference twins.
  void Forward(bool reference) {
    const int h = kHidden, b = batch_, o = spec_.obs, mh = Nodes() * h;
    if (reference) {
      StateProjectionForwardReference(h1_.data(), w_proj_.data(), b_proj_.data(), obs_.data(), mh,
                                      o, b);
    } else {
      StateProjectionForward(h1_.data(), w_proj_.data(), b_proj_.data(), obs_.data(), mh, o, b);
    }
    for (const auto& [first, count] : runs_) {
      const int k = ParentActions(first);
      float* h1 = h1_.data() + size_t(first) * h * b;
      float* h2 = h2_.data() + size_t(first) * h * b;
      if (k > 0) {  // The run's parent-action parts, stacked: [count*H x K] onto [count*H x B].
        const float* pa =
            action_.data() + size_t(act_offset_[size_t(spec_.parent[size_t(first)])]) * b;
        const float* w = w_pa_.data() + pa_offset_[size_t(first)];
        if (reference) {
          DenseForwardReference(h1, w, nullptr, pa, count * h, k, b, true);
        } else {
          DenseForward(h1, w, nullptr, pa, count * h, k, b, true);
        }
      }
      ReluForward(h1, h1, int64_t{count} * h * b);
      const float* w2 = w2_.data() + size_t(first) * h * h;
      const float* b2 = b2_.data() + size_t(first) * h;
      if (reference) {
        for (int g = 0; g < count; ++g) {
          DenseForwardReference(h2 + size_t(g) * h * b, w2 + size_t(g) * h * h, b2 + g * h,
                                h1 + size_t(g) * h * b, h, h, b);
        }
      } else {
        DenseForwardGrouped(h2, w2, b2, h1, count, h, h, b);
      }
      ReluForward(h2, h2, int64_t{count} * h * b);
      for (int i = first; i < first + count; ++i) {
        const int a = spec_.actions[size_t(i)];
        float* head = head_.data() + size_t(head_offset_[size_t(i)]) * b;
        const float* hi = h2_.data() + size_t(i) * h * b;
        const float* w3 = w3_.data() + size_t(head_offset_[size_t(i)]) * h;
        const float* b3 = b3_.data() + head_offset_[size_t(i)];
        float* act = action_.data() + size_t(act_offset_[size_t(i)]) * b;
        if (reference) {
          DenseForwardReference(head, w3, b3, hi, 2 * a, h, b);
          for (int e = 0; e < a * b; ++e) act[e] = static_cast<float>(std::tanh(double{head[e]}));
        } else {
          DenseForward(head, w3, b3, hi, 2 * a, h, b);
          TanhGaussianForward(act, pre_.data() + size_t(act_offset_[size_t(i)]) * b, nullptr, head,
                              head + size_t(a) * b, nullptr, a, b);
        }
      }
    }
  }

 private:
  ActorSpec spec_;
  int batch_;
  std::vector<int> pa_offset_, head_offset_, act_offset_;
  std::vector<std::pair<int, int>> runs_;  // (first node, count)
  Floats w_proj_, b_proj_, w_pa_, w2_, b2_, w3_, b3_, obs_;
  Floats h1_, h2_, head_, pre_, action_;
};

// Latency of one acting forward; counter `us` = microseconds of CPU time per forward.
void BM_ActorForward(benchmark::State& state, const ActorSpec& spec, int batch) {
  Actor actor(spec, batch);
  if (FirstRun(g_row)) {
    actor.Forward(true);
    const Floats want = actor.action();
    actor.Forward(false);
    std::string why;
    if (!Matches(actor.action(), want, 4 * spec.obs, "action", &why)) {
      return state.SkipWithError(why.c_str());
    }
  }
  const double start = ProcessCpuSeconds();
  for (auto _ : state) {
    actor.Forward(false);
    benchmark::DoNotOptimize(actor.action().data());
    benchmark::ClobberMemory();
  }
  const double seconds = ProcessCpuSeconds() - start;
  Report(state, actor.Flops(), batch);
  state.counters["us"] = 1e6 * seconds / static_cast<double>(state.iterations());
}

// The FMA loop itself as a row: a re-measurement inside the run (noise indicator).
void BM_FmaPeak(benchmark::State& state) {
  constexpr int64_t kIterations = int64_t{1} << 16;
  for (auto _ : state) FmaChains(kIterations);
  Report(state, FmaFlopsPerIteration() * kIterations, 0);
  state.SetLabel(FmaVectorName());
}

// ---------------------------------------------------------------------------------------------
// Rows. Batches: all five for the 256 x 256 layer and the projections; 256 and 4096 otherwise.
// snprintf into a string (not operator+: GCC 12 raises a false -Wrestrict on it).
template <typename... Args>
std::string Format(const char* format, Args... args) {
  char buf[128];
  std::snprintf(buf, sizeof buf, format, args...);
  return buf;
}

std::string Name(const char* family, const std::string& shape, int batch) {
  return Format("%s/%s/B%d", family, shape.c_str(), batch);
}
std::string Nk(int n, int k) { return Format("N%d_K%d", n, k); }

template <typename F, typename... Args>
void Register(const std::string& name, F fn, Args... args) {
  benchmark::RegisterBenchmark(name.c_str(), [name, fn, args...](benchmark::State& state) {
    g_row = name;
    fn(state, args...);
  });
}

void RegisterAll() {
  const std::vector<int> all_batches{1, 16, 256, 1024, 4096}, big_batches{256, 4096};
  Register("FmaPeak", BM_FmaPeak);

  // Hidden layer 256 x 256.
  for (int b : all_batches) {
    Register(Name("DenseForward", Nk(256, 256), b), BM_DenseForward, 256, 256, b);
    Register(Name("DenseBackward", Nk(256, 256), b), BM_DenseBackward, 256, 256, b, true);
  }
  // Fused state projections: hopper-3p (m 3, O 11), walker2d-5p (5, 17), humanoid-5p (5, 376);
  // SAC on Hopper (1, 11) and Walker2d (1, 17).
  const std::vector<std::pair<int, int>> projections{{3, 11}, {5, 17}, {5, 376}, {1, 11}, {1, 17}};
  for (const auto& [m, o] : projections) {
    const std::string shape = Format("M%d_O%d", m * kHidden, o);
    for (int b : all_batches) {
      Register(Name("StateProjectionForward", shape, b), BM_StateProjectionForward, m, o, b);
      Register(Name("StateProjectionBackward", shape, b), BM_StateProjectionBackward, m, o, b);
    }
  }
  // Unfused first layers of the critics (obs + all actions): 11+3, 17+6, 376+17 -> 256.
  // Backward without dx (nothing upstream of the critic input needs it).
  for (int k : {14, 23, 393}) {
    for (int b : big_batches) {
      Register(Name("DenseForward", Nk(256, k), b), BM_DenseForward, 256, k, b);
      Register(Name("DenseBackward", Format("N256_K%d_nodx", k), b), BM_DenseBackward, 256, k, b,
               false);
    }
  }
  // Heads 256 -> 2|A| (|A| = 3, 6, 17 whole-policy; 2, 6, 8 per node) and the critic output 1.
  for (int n : {1, 2, 6, 8, 12, 34}) {
    for (int b : big_batches) {
      Register(Name("DenseForward", Nk(n, 256), b), BM_DenseForward, n, 256, b);
      Register(Name("DenseBackward", Nk(n, 256), b), BM_DenseBackward, n, 256, b, true);
    }
  }
  // Grouped 256 x 256: G 2 (twin critics), G 4 (humanoid-5p's depth-1 limbs).
  for (int g : {2, 4}) {
    for (int b : big_batches) {
      const std::string shape = Format("G%d_N256_K256", g);
      Register(Name("DenseForwardGrouped", shape, b), BM_DenseForwardGrouped, g, 256, 256, b);
      Register(Name("DenseBackwardGrouped", shape, b), BM_DenseBackwardGrouped, g, 256, 256, b);
    }
  }
  // Tanh-Gaussian heads, |A| = 3, 6, 17.
  for (int a : {3, 6, 17}) {
    for (int b : big_batches) {
      const std::string shape = Format("A%d", a);
      Register(Name("TanhGaussianForward", shape, b), BM_TanhGaussianForward, a, b);
      Register(Name("TanhGaussianBackward", shape, b), BM_TanhGaussianBackward, a, b);
    }
  }
  // Batch 1 with few inputs, row-major (DenseForward) against column-major: the parents' actions
  // (K 1-8 -> 256) and the state projections (K 11, 17 -> 768, 1280), up to where rows lead.
  for (const auto& [n, k] : std::vector<std::pair<int, int>>{
           {256, 1}, {256, 2}, {256, 8}, {768, 11}, {1280, 17}, {256, 32}, {256, 48}, {256, 64},
           {256, 96}, {256, 128}, {256, 256}, {1280, 376}}) {
    Register(Name("DenseForward", Nk(n, k), 1), BM_DenseForward, n, k, 1);
    Register(Name("DenseForwardColumns", Nk(n, k), 1), BM_DenseForwardColumns, n, k);
  }
  // Batch-1 acting latency of whole actors. Goals: hopper-3p <= 10 us, humanoid-5p <= 30 us.
  Register("ActorForward/hopper-3p/B1", BM_ActorForward, kHopper3p, 1);
  Register("ActorForward/humanoid-5p/B1", BM_ActorForward, kHumanoid5p, 1);
  Register("FmaPeak/end", BM_FmaPeak);
}

}  // namespace
}  // namespace bsac::kernels

int main(int argc, char** argv) {
  using namespace bsac::kernels;
  g_peak_gflops = MeasureFmaPeakGflops();
  benchmark::AddCustomContext("fma_peak_gflops", std::to_string(g_peak_gflops));
  benchmark::AddCustomContext("fma_peak_vector", FmaVectorName());
  benchmark::AddCustomContext("blas_core", BlasCoreName());
  benchmark::AddCustomContext("isa", bsac::kernels::IsaDescription());
  RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
