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

/// One contiguous run of candidates: members[begin, end) of a cell row, with their positions [m]
/// and reaches [m] in the same order.
struct CandidateRun {
  const double *x, *y, *z, *reach;
  const std::uint32_t* members;
  std::uint32_t begin, end;
};

/// Extra slots past `found` + the runs' candidates that collect_partners may write (whole vectors).
inline constexpr std::size_t kCollectSlack = 16;

/// Appends, run after run and in order within each, members[b] of every candidate b with
/// |x_i - x_b|^2 < max(R_i, reach[b])^2 to out[found...], and returns the new count. `out` must
/// hold found + (all runs' candidates) + kCollectSlack entries. `level`: the instruction set (which
/// the host must run); every level gives the same list.
std::size_t collect_partners(pair::SimdLevel level, const Candidate& probe, const CandidateRun* runs, std::size_t n_runs,
                             std::uint32_t* out, std::size_t found);

}  // namespace deflect::solver::detail
