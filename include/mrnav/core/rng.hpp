// Seeded random number generator with named, independent streams (xoshiro256** seeded through
// SplitMix64). No global state: every stream is derived from an explicit seed and a name, so a
// scenario seed fixes every random draw of a run, and adding a stream never shifts another one.
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>

namespace mrnav {

/// 64-bit FNV-1a hash of a string (stable across platforms and runs).
constexpr std::uint64_t fnv1a64(std::string_view s, std::uint64_t h = 0xcbf29ce484222325ULL) {
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

/// SplitMix64 step: advances `state` and returns a well-mixed 64-bit value.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Deterministic pseudo-random generator (xoshiro256**). Distributions are implemented here
/// rather than with <random>'s, whose results differ between standard libraries.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : seed_(seed) {
    std::uint64_t sm = seed;
    for (auto& w : s_) w = splitmix64(sm);
  }

  /// Independent child stream identified by `name` (depends on this stream's seed, not on how
  /// many numbers this stream has drawn).
  Rng stream(std::string_view name) const {
    std::uint64_t h = fnv1a64(name, seed_ ^ 0x6a09e667f3bcc909ULL);
    return Rng(splitmix64(h));
  }
  /// Child stream identified by a name and an index (e.g. "robot", 3). Index 0 differs from
  /// stream(name) too (hence index + 1).
  Rng stream(std::string_view name, std::uint64_t index) const {
    std::uint64_t h = fnv1a64(name, seed_ ^ 0x6a09e667f3bcc909ULL) ^ ((index + 1) * 0x9e3779b97f4a7c15ULL);
    return Rng(splitmix64(h));
  }

  std::uint64_t seed() const { return seed_; }

  /// Next raw 64-bit value.
  std::uint64_t next_u64() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform01(); }
  /// Uniform integer in [lo, hi] (inclusive), without modulo bias.
  std::int64_t uniform_int(std::int64_t lo, std::int64_t hi) {
    const std::uint64_t span = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo) + 1;
    if (span == 0) return static_cast<std::int64_t>(next_u64());  // full 64-bit range
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % span;
    std::uint64_t x;
    do {
      x = next_u64();
    } while (x >= limit);
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(lo) + x % span);
  }
  /// True with probability p.
  bool bernoulli(double p) { return uniform01() < p; }
  /// Normal(mean, stddev) by the Box-Muller transform (one value per call, no cached state).
  double normal(double mean, double stddev) {
    double u1 = uniform01();
    while (u1 <= 0.0) u1 = uniform01();
    const double u2 = uniform01();
    constexpr double kTwoPi = 6.283185307179586476925;
    return mean + stddev * std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
  }
  /// Exponential with the given mean (> 0).
  double exponential(double mean) {
    double u = uniform01();
    return -mean * std::log1p(-u);
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t seed_;
  std::uint64_t s_[4];
};

}  // namespace mrnav
