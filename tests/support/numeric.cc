#include "tests/support/numeric.h"

#include <algorithm>
#include <cmath>

#include "kernels/rng.h"

namespace bsac::testing {

std::vector<float> RandomFloats(int64_t n, uint64_t seed, float lo, float hi) {
  std::vector<float> v(static_cast<size_t>(n));
  kernels::FillUniform(v.data(), n, lo, hi, seed, 0);
  return v;
}

std::vector<double> ToDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }

double NormalisedError(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0.0, den = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - b[i]) * (a[i] - b[i]);
    den += a[i] * a[i];
  }
  if (den == 0.0) return num == 0.0 ? 0.0 : INFINITY;
  return num / den;
}

double NormalisedError(const std::vector<float>& a, const std::vector<float>& b) {
  return NormalisedError(ToDouble(a), ToDouble(b));
}

double WorstRatio(const float* a, const float* b, int64_t n, double atol, double rtol) {
  double worst = 0.0;
  for (int64_t i = 0; i < n; ++i) {
    const double diff = std::abs(double{a[i]} - b[i]);
    if (std::isnan(diff)) return INFINITY;
    worst = std::max(worst, diff / (atol + rtol * std::abs(double{b[i]})));
  }
  return worst;
}

double L1(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += std::abs(x);
  return s;
}

std::vector<double> CentralDifferences(const std::function<double(const std::vector<double>&)>& f,
                                       std::vector<double> x, double h) {
  std::vector<double> g(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double saved = x[i];
    x[i] = saved + h;
    const double up = f(x);
    x[i] = saved - h;
    const double down = f(x);
    x[i] = saved;
    g[i] = (up - down) / (2.0 * h);
  }
  return g;
}

double WorstRelativeToReference(const float* a, const std::vector<double>& b) {
  double rms = 0;
  for (double x : b) rms += x * x;
  rms = std::sqrt(rms / static_cast<double>(b.size()));
  double worst = 0;
  for (size_t i = 0; i < b.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - b[i]) / (1e-5 * (std::abs(b[i]) + rms) + 1e-30));
  }
  return worst;
}

}  // namespace bsac::testing
