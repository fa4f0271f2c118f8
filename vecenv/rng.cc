#include "vecenv/rng.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace bsac::vecenv {

std::uint64_t SplitMix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream) {
  return SplitMix64(SplitMix64(seed) ^ SplitMix64(~stream));
}

Rng Rng::ForStream(std::uint64_t seed, std::uint64_t stream) {
  return Rng(StreamSeed(seed, stream));
}

double Rng::Normal() {
  // z = sqrt(-2 ln(1 - u1)) cos(2 pi u2); 1 - u1 is in (0, 1], so the log is finite.
  const double u1 = Uniform();
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::string Rng::State() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

void Rng::SetState(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 engine;
  in >> engine;
  if (in.fail()) {
    throw std::invalid_argument("Rng::SetState: not an mt19937_64 state text (" +
                                std::to_string(state.size()) + " characters)");
  }
  in >> std::ws;
  if (!in.eof()) {
    throw std::invalid_argument("Rng::SetState: trailing characters after the engine state");
  }
  engine_ = engine;
}

}  // namespace bsac::vecenv
