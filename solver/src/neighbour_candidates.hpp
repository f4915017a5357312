#pragma once
// The innermost test of the cell pair search (neighbours.cpp): which members of one run of a cell
// row lie within max(R_i, R_j) of particle i. Compiled for SSE2, AVX2 and AVX-512F in one unit and
// picked at run time, like the solid pair batch; every variant makes the same comparisons on the
// same rounded values, so the list does not depend on the host.
#include "deflect/solver/simd.hpp"

#include <cstddef>
#include <cstdint>

namespace deflect::solver::detail {

/// The scanning particle: its position [m] and reach R_i = extent * h_i [m].
struct Candidate {
  double x = 0.0, y = 0.0, z = 0.0, reach = 0.0;
};

/// Extra slots past `found + (end - begin)` that collect_partners may write (whole vectors).
inline constexpr std::size_t kCollectSlack = 16;

/// Appends members[b] for every b in [begin, end) with |x_i - x_b|^2 < max(R_i, reach[b])^2 to
/// out[found...], in order, and returns the new count. `out` must hold found + (end - begin) +
/// kCollectSlack entries. `level`: the instruction set (which the host must run); every level
/// gives the same list.
std::size_t collect_partners(pair::SimdLevel level, const Candidate& probe, const double* x, const double* y, const double* z,
                             const double* reach, const std::uint32_t* members, std::uint32_t begin,
                             std::uint32_t end, std::uint32_t* out, std::size_t found);

}  // namespace deflect::solver::detail
