#pragma once
/// Seeded, portable random numbers: SplitMix64 and doubles built from its bits.
///
/// Written here rather than taken from <random> because the standard distributions are
/// implementation-defined: the same seed must give bit-identical runs on every standard
/// library, and a study's per-run seeds must not depend on anything but (master seed, index).
#include <cmath>
#include <cstdint>
#include <numbers>

namespace rt {

/// SplitMix64 (Steele, Lea, Flood 2014): a fast 64-bit generator with a full period.
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Standard normal (Box-Muller; uses two uniforms).
  double Normal() {
    const double u1 = 1.0 - Uniform();  // (0, 1]
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  uint64_t state_;
};

/// A seed derived from (seed, stream): independent streams for robots, runs, purposes.
inline uint64_t DeriveSeed(uint64_t seed, uint64_t stream) {
  SplitMix64 mix(seed ^ (0x632be59bd9b4e019ULL * (stream + 1)));
  mix.Next();
  return mix.Next();
}

}  // namespace rt
