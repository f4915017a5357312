#pragma once
// Deterministic random numbers for campaign planning.
//
// std::uniform_real_distribution is implementation-defined, so a campaign planned with
// libstdc++ could differ from one planned with libc++. Every draw in deflect::sampling and
// deflect::surrogate goes through unit_uniform(), which maps a raw 64-bit mt19937_64 output
// to [0, 1) the same way on every platform.
#include <cstdint>
#include <random>

namespace deflect::sampling {

using Rng = std::mt19937_64;

/// Uniform double in [0, 1): the top 53 bits of one 64-bit draw.
inline double unit_uniform(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Uniform integer in [0, n) without modulo bias (rejects the incomplete top block; n > 0).
inline std::uint64_t uniform_index(Rng& rng, std::uint64_t n) {
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  std::uint64_t draw = rng();
  while (draw >= limit) draw = rng();
  return draw % n;
}

/// splitmix64 finaliser: a bijective 64-bit mix with good avalanche.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Seed of scan `scan_index` of a campaign. A resumed campaign re-derives the same seed, so
/// it plans exactly the runs an uninterrupted one would; neighbouring scans get unrelated
/// streams because both inputs pass through the mix.
inline std::uint64_t scan_seed(std::uint64_t campaign_seed, int scan_index) {
  return splitmix64(splitmix64(campaign_seed) ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(scan_index)));
}

}  // namespace deflect::sampling
