#pragma once
// Space-filling designs in the unit cube of a ParameterSpace, honouring its constraints.
// Every function returns unit coordinates (rows = points); map them with
// ParameterSpace::to_physical. All are deterministic for a given Rng state.
#include <cstddef>
#include <span>

#include "deflect/sampling/parameter_space.hpp"
#include "deflect/sampling/random.hpp"

namespace deflect::sampling {

/// Limits on rejection sampling: a constraint set that rejects this many consecutive draws is
/// reported as leaving (almost) no volume rather than looping for ever.
inline constexpr std::size_t max_consecutive_rejections = 100'000;

/// One uniformly distributed point of the constrained cube, by rejection. Throws
/// std::runtime_error naming the most often violated constraint when no draw is accepted.
void draw_unit_point(const ParameterSpace& space, Rng& rng, std::span<double> unit_point);

/// n independent uniform points of the constrained cube.
[[nodiscard]] PointSet random_design(const ParameterSpace& space, std::size_t n, Rng& rng);

/// Latin hypercube: each axis is cut into n equal strata and every stratum holds exactly one
/// point. A point that violates a constraint is re-drawn inside its own strata, then (if its
/// strata combination is infeasible) swaps one coordinate's stratum with another point, so
/// the one-per-stratum property survives the constraints. Throws when that fails.
[[nodiscard]] PointSet latin_hypercube(const ParameterSpace& space, std::size_t n, Rng& rng);

/// Mitchell's best-candidate generator (Mitchell 1991): the i-th new point is the farthest,
/// from all points placed so far (`existing` included), of m*i fresh uniform candidates
/// (m = candidates_per_point; at least m candidates for the first point).
[[nodiscard]] PointSet mitchell_design(const ParameterSpace& space, std::size_t n, Rng& rng,
                                       std::size_t candidates_per_point = 10, const PointSet& existing = {});

}  // namespace deflect::sampling
