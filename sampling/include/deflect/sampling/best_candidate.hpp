#pragma once
// Best-candidate selection for adaptive scans: from a pool of candidates (e.g. points a
// surrogate predicts inside the target window) pick k that fill the gaps between the runs
// already run or planned. Greedy farthest-first in the normalised cube: each pick is the
// candidate whose distance to its nearest point — existing or already picked — is largest.
#include <cstddef>
#include <vector>

#include "deflect/sampling/parameter_space.hpp"

namespace deflect::sampling {

struct Selection {
  std::vector<std::size_t> indices;   ///< rows of the candidate pool, in pick order
  std::vector<double> nearest_distance;  ///< each pick's distance to its nearest point when picked
};

/// Deterministic: ties go to the lowest candidate index; with no existing points the first
/// pick is candidate 0 (the pool is random already). Distances to `existing` come from a
/// nanoflann k-d tree; distances to picks are updated exactly after each pick, O(N·k).
/// Throws std::invalid_argument when k exceeds the pool, dimensions differ, or a coordinate
/// is not finite.
[[nodiscard]] Selection select_best_candidates(const PointSet& candidates, const PointSet& existing, std::size_t k);

/// Smallest pairwise Euclidean distance between rows (infinity for fewer than two rows).
[[nodiscard]] double min_pairwise_distance(const PointSet& points);

/// Rows `indices` of `points`, in that order.
[[nodiscard]] PointSet take_rows(const PointSet& points, const std::vector<std::size_t>& indices);

}  // namespace deflect::sampling
