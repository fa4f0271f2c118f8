// Per-environment random streams: (pool seed s, env id i) -> SplitMix64 -> std::mt19937_64.
// Doubles are built from the top 53 bits ((x >> 11) * 2^-53), not with <random>'s
// distributions, so that a stream gives the same numbers with every standard library. The state
// round-trips through text, for checkpoints.
#pragma once

#include <cstdint>
#include <random>
#include <string>

namespace bsac::vecenv {

// SplitMix64 (Steele, Lea, Flood 2014): one step of the generator starting at x.
std::uint64_t SplitMix64(std::uint64_t x);

// The seed of stream `stream` (env id) of a pool seeded with `seed`.
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream);

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}
  // Stream `stream` of base seed `seed`: Rng(StreamSeed(seed, stream)).
  static Rng ForStream(std::uint64_t seed, std::uint64_t stream);

  std::uint64_t NextU64() { return engine_(); }
  // u in [0, 1).
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1p-53; }
  // lo + (hi - lo) * u, as numpy's uniform(lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal by Box-Muller; two draws per call, nothing cached (the state stays the
  // engine's alone).
  double Normal();

  // The engine's state in the standard's text form (about 6.5 kB of decimal words).
  std::string State() const;
  // Throws std::invalid_argument when `state` is not a text that State() produced.
  void SetState(const std::string& state);

  bool operator==(const Rng& other) const { return engine_ == other.engine_; }

 private:
  std::mt19937_64 engine_;
};

}  // namespace bsac::vecenv
