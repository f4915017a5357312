#pragma once
// Pair search for variable smoothing lengths. A pair (i, j) interacts when
// r_ij < extent * max(h_i, h_j): that covers the gather kernel W(r, h_i), the scatter kernel
// W(r, h_j) and the symmetric W(r, (h_i + h_j)/2). Each pair is listed once; pairs of two ghosts
// are dropped (no owned particle needs them).
#include "deflect/solver/particles.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace deflect::solver {

struct PairList {
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> second;
  std::size_t size() const { return first.size(); }
};

/// k-d tree search (nanoflann). `n_owned` separates owned particles from ghosts.
/// Each particle is queried with its own radius extent*h_i and keeps partners with h_j < h_i
/// (ties broken by index), so each pair is found exactly once, from its larger-h member.
void find_pairs(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
                double kernel_extent, PairList& pairs);

/// O(N^2) reference used by the tests.
void find_pairs_brute_force(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                            std::size_t n_owned, double kernel_extent, PairList& pairs);

}  // namespace deflect::solver
