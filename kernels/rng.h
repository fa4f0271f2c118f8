// Counter-based random numbers (Philox4x32-10, Salmon et al. 2011, as in Random123).
//
// A draw is a pure function of (seed, stream, index): there is no hidden state to share between
// threads, so a result never depends on which thread draws or in which order. Streams separate
// independent consumers (env i of a pool, the noise of update k, ...).
#pragma once

#include <array>
#include <cstdint>

namespace bsac::kernels {

// One Philox4x32-10 block: 4 x 32 random bits from a 128-bit counter and a 64-bit key.
std::array<uint32_t, 4> Philox4x32(const std::array<uint32_t, 4>& counter,
                                   const std::array<uint32_t, 2>& key);

// A position in the random sequence of (seed, stream). Cheap to copy and to save: its three
// integers are its whole state. Each call consumes one counter (4 x 32 bits).
class RandomStream {
 public:
  RandomStream() = default;
  RandomStream(uint64_t seed, uint64_t stream, uint64_t position = 0)
      : seed_(seed), stream_(stream), position_(position) {}

  uint64_t seed() const { return seed_; }
  uint64_t stream() const { return stream_; }
  uint64_t position() const { return position_; }

  // 4 x 32 random bits; advances by one.
  std::array<uint32_t, 4> NextBits();
  // Uniform in [0, 1): a double with 53 random bits; advances by one.
  double Uniform();
  // Uniform in [lo, hi); advances by one.
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal (Box-Muller on 2 x 53 bits); advances by one.
  double Normal();

 private:
  uint64_t seed_ = 0;
  uint64_t stream_ = 0;
  uint64_t position_ = 0;
};

// out[i] = standard normal number i of (seed, stream), i in [offset, offset + n).
// Element i is the same whatever n, offset or thread computes it.
void FillNormal(float* out, int64_t n, uint64_t seed, uint64_t stream, uint64_t offset = 0);

// out[i] = uniform number i of (seed, stream) in [lo, hi).
void FillUniform(float* out, int64_t n, float lo, float hi, uint64_t seed, uint64_t stream,
                 uint64_t offset = 0);

}  // namespace bsac::kernels
