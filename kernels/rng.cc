#include "kernels/rng.h"

#include <cmath>
#include <numbers>

namespace bsac::kernels {
namespace {

constexpr uint32_t kMul0 = 0xD2511F53u;
constexpr uint32_t kMul1 = 0xCD9E8D57u;
constexpr uint32_t kWeyl0 = 0x9E3779B9u;  // golden ratio
constexpr uint32_t kWeyl1 = 0xBB67AE85u;  // sqrt(3) - 1

// The counter of element `index` of (seed, stream): (index, stream) as 2 x 64 bits; the key is
// the seed. Distinct (stream, index) pairs give distinct counters, hence independent blocks.
std::array<uint32_t, 4> Block(uint64_t seed, uint64_t stream, uint64_t index) {
  return Philox4x32({static_cast<uint32_t>(index), static_cast<uint32_t>(index >> 32),
                     static_cast<uint32_t>(stream), static_cast<uint32_t>(stream >> 32)},
                    {static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)});
}

// 53 bits from two words -> [0, 1).
double ToUnit(uint32_t hi, uint32_t lo) {
  const uint64_t bits = (static_cast<uint64_t>(hi) << 21) ^ (lo >> 11);
  return static_cast<double>(bits & ((uint64_t{1} << 53) - 1)) * 0x1.0p-53;
}

// Box-Muller: u1 in (0, 1], u2 in [0, 1) -> N(0, 1).
double BoxMuller(const std::array<uint32_t, 4>& b) {
  const double u1 = 1.0 - ToUnit(b[0], b[1]);
  const double u2 = ToUnit(b[2], b[3]);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

std::array<uint32_t, 4> Philox4x32(const std::array<uint32_t, 4>& counter,
                                   const std::array<uint32_t, 2>& key) {
  std::array<uint32_t, 4> c = counter;
  std::array<uint32_t, 2> k = key;
  for (int round = 0; round < 10; ++round) {
    const uint64_t p0 = static_cast<uint64_t>(kMul0) * c[0];
    const uint64_t p1 = static_cast<uint64_t>(kMul1) * c[2];
    c = {static_cast<uint32_t>(p1 >> 32) ^ c[1] ^ k[0], static_cast<uint32_t>(p1),
         static_cast<uint32_t>(p0 >> 32) ^ c[3] ^ k[1], static_cast<uint32_t>(p0)};
    k[0] += kWeyl0;
    k[1] += kWeyl1;
  }
  return c;
}

std::array<uint32_t, 4> RandomStream::NextBits() { return Block(seed_, stream_, position_++); }

double RandomStream::Uniform() {
  const auto b = NextBits();
  return ToUnit(b[0], b[1]);
}

double RandomStream::Normal() { return BoxMuller(NextBits()); }

void FillNormal(float* out, int64_t n, uint64_t seed, uint64_t stream, uint64_t offset) {
  for (int64_t i = 0; i < n; ++i) {
    out[i] = static_cast<float>(BoxMuller(Block(seed, stream, offset + i)));
  }
}

void FillUniform(float* out, int64_t n, float lo, float hi, uint64_t seed, uint64_t stream,
                 uint64_t offset) {
  for (int64_t i = 0; i < n; ++i) {
    const auto b = Block(seed, stream, offset + i);
    out[i] = static_cast<float>(lo + (static_cast<double>(hi) - lo) * ToUnit(b[0], b[1]));
  }
}

}  // namespace bsac::kernels
