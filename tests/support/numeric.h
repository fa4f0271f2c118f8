// Test support: seeded random data, error measures and central finite differences.
// One tolerance policy: compare kernels with NormalisedError (ggml's mse(a, b) / mse(a, 0)) or
// element-wise with |a - b| <= atol + rtol |b|.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace bsac::testing {

// n values uniform in [lo, hi), from the counter-based stream (seed, 0).
std::vector<float> RandomFloats(int64_t n, uint64_t seed, float lo = -1.0f, float hi = 1.0f);
std::vector<double> ToDouble(const std::vector<float>& v);

// sum (a - b)^2 / sum a^2; 0 when both are zero.
double NormalisedError(const std::vector<double>& a, const std::vector<double>& b);
double NormalisedError(const std::vector<float>& a, const std::vector<float>& b);
// Largest |a_i - b_i| / (atol + rtol |b_i|): <= 1 means every element is within tolerance.
double WorstRatio(const float* a, const float* b, int64_t n, double atol, double rtol);
// Against a float64 reference (PyTorch): max over elements of |a - b| / (1e-5 (|b| + rms(b))),
// <= 1 passes; the rms term keeps elements near zero from demanding more than float can give.
double WorstRelativeToReference(const float* a, const std::vector<double>& b);
// sum of |v_i|.
double L1(const std::vector<double>& v);

// d f / d x_i by central differences with step h, for every i.
std::vector<double> CentralDifferences(const std::function<double(const std::vector<double>&)>& f,
                                       std::vector<double> x, double h = 1e-5);

}  // namespace bsac::testing
