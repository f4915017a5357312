// Pair search with cell-linked lists on a hierarchy of cell sizes.
//
// Why not a k-d tree (nanoflann, the previous search): it was rebuilt and queried every list build
// and cost a third of a step; a fixed-radius search on a grid needs no tree, no per-query result
// set and no sort, and its cost per particle is a fixed stencil (LAMMPS bins, SWIFT cells).
//
// Levels. Each particle's search radius R_i = extent h_i puts it on level L_i, the smallest L
// with cell size c_L = R_min 2^L >= R_i. A graded target (h growing 4x outward) thus has 2-3
// levels, each binned on a grid of its own size, and no particle scans cells sized for another.
// A pair (i, j) is recorded once:
//   - same level: from a half stencil (the particle's own cell with the particles after it, and the
//     cells of the half space ahead of it), cut-off max(R_i, R_j) <= the level's largest reach;
//   - across levels: from the member on the higher level (the larger R, hence the larger h), which
//     scans the lower level's grid over its own R_i; cut-off R_i = max(R_i, R_j).
// Pairs of two ghosts are dropped (no owned particle needs them).
//
// Cells are half the level's largest reach wide; each particle scans the rows of cells of its half
// stencil, each row cut to the x range its ball can reach (rows of a grid are contiguous in the
// cell-ordered copy of positions, so a scan is a sweep through memory).
//
// Determinism: particles are scanned in index order, cells within a level in grid order and
// particles within a cell in index order (a stable counting sort), so the list is a function of
// the positions alone; threads take contiguous blocks of particles and their lists are
// concatenated in block order: the same list for any thread count.
#include "deflect/solver/neighbours.hpp"

#include "deflect/solver/parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace deflect::solver {

namespace {

/// floor(coordinate) as a cell index, clamped in floating point first (no overflow on a far point).
inline int clamp_cell(double coordinate, int lo, int hi) {
  return static_cast<int>(std::clamp(std::floor(coordinate), static_cast<double>(lo), static_cast<double>(hi)));
}

/// The threads' lists one after the other, in thread order.
void concatenate(std::span<const PairList> parts, PairList& out) {
  std::size_t total = 0;
  for (const auto& part : parts) total += part.size();
  out.first.resize(total);
  out.second.resize(total);
  std::size_t at = 0;
  for (const auto& part : parts) {
    std::copy(part.first.begin(), part.first.end(), out.first.begin() + static_cast<std::ptrdiff_t>(at));
    std::copy(part.second.begin(), part.second.end(), out.second.begin() + static_cast<std::ptrdiff_t>(at));
    at += part.size();
  }
}

}  // namespace

void CellPairSearch::bin(std::span<const Vec3> x, std::span<const double> h, double kernel_extent) {
  const std::size_t n = x.size();
  double r_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) r_min = std::min(r_min, kernel_extent * h[i]);
  level_of_.resize(n);
  int levels = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // The smallest L with R_min 2^L >= R_i (the loops correct log2's rounding at exact powers).
    const double reach = kernel_extent * h[i];
    int level = std::clamp(static_cast<int>(std::ceil(std::log2(reach / r_min))), 0, 60);
    while (level > 0 && r_min * std::ldexp(1.0, level - 1) >= reach) --level;
    while (level < 60 && r_min * std::ldexp(1.0, level) < reach) ++level;
    level_of_[i] = static_cast<std::uint8_t>(level);
    levels = std::max(levels, level + 1);
  }
  levels_.resize(static_cast<std::size_t>(levels));
  for (auto& grid : levels_) {
    grid.count = 0;
    grid.reach_max = 0.0;
  }
  for (std::size_t i = 0; i < n; ++i) {
    Level& grid = levels_[level_of_[i]];
    grid.lower = grid.count == 0 ? x[i] : grid.lower.cwiseMin(x[i]);
    grid.upper = grid.count == 0 ? x[i] : grid.upper.cwiseMax(x[i]);
    grid.reach_max = std::max(grid.reach_max, kernel_extent * h[i]);
    ++grid.count;
  }
  for (auto& grid : levels_) {
    // Cells of half the level's largest reach: the stencil then reaches two cells each way and
    // scans ~(2.5 R)^3 / 2 of volume per particle instead of (3 R)^3 / 2 with cells of R (LAMMPS
    // bins at half the cut-off for the same reason).
    grid.cell = 0.5 * grid.reach_max;
    if (grid.count == 0) {
      grid.cell_start.assign(1, 0);
      grid.span = 1;
      continue;
    }
    // A sparse level spread wide (a few coarse particles around a fine core) would need a huge grid;
    // coarser cells are still correct (the stencil shrinks to fewer cells), so the cell grows until
    // the grid has at most ~8 cells per particle.
    for (;;) {
      std::size_t cells = 1;
      for (int a = 0; a < 3; ++a) {
        grid.dims[a] = 1 + static_cast<int>(std::floor((grid.upper[a] - grid.lower[a]) / grid.cell));
        cells *= static_cast<std::size_t>(grid.dims[a]);
      }
      if (cells <= 8 * grid.count + 64) break;
      grid.cell *= 1.5;
    }
    grid.inv_cell = 1.0 / grid.cell;
    // Two particles of the level less than reach_max apart are at most `span` cells apart per axis.
    grid.span = 1;
    while (grid.span * grid.cell < grid.reach_max) ++grid.span;
    grid.cell_start.assign(static_cast<std::size_t>(grid.dims[0]) * grid.dims[1] * grid.dims[2] + 1, 0);
  }
  // Stable counting sort of every particle into its level's cells.
  cell_of_.resize(n);
  slot_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Level& grid = levels_[level_of_[i]];
    const auto c = grid.coordinates(x[i]);
    cell_of_[i] = static_cast<std::uint32_t>(grid.index(c[0], c[1], c[2]));
    ++grid.cell_start[cell_of_[i] + 1];
  }
  for (auto& grid : levels_) {
    for (std::size_t c = 1; c < grid.cell_start.size(); ++c) grid.cell_start[c] += grid.cell_start[c - 1];
    grid.members.resize(grid.count);
    grid.member_x.resize(grid.count);
    grid.member_reach.resize(grid.count);
    grid.fill.assign(grid.cell_start.begin(), grid.cell_start.end());
  }
  for (std::size_t i = 0; i < n; ++i) {
    Level& grid = levels_[level_of_[i]];
    const std::uint32_t slot = grid.fill[cell_of_[i]]++;
    slot_of_[i] = slot;
    grid.members[slot] = static_cast<std::uint32_t>(i);
    grid.member_x[slot] = x[i];
    grid.member_reach[slot] = kernel_extent * h[i];
  }
}

std::array<int, 3> CellPairSearch::Level::coordinates(const Vec3& p) const {
  std::array<int, 3> c{};
  for (int a = 0; a < 3; ++a) {
    c[a] = clamp_cell((p[a] - lower[a]) * inv_cell, 0, dims[a] - 1);
  }
  return c;
}

void CellPairSearch::find(std::span<const Vec3> x, std::span<const double> h, std::size_t n_owned,
                          double kernel_extent, PairList& pairs) {
  bin(x, h, kernel_extent);
  // Particles are scanned in index order (the Morton order of the domain), so that consecutive
  // pairs touch nearby particles; each thread takes a contiguous block of particles and the
  // blocks' lists are concatenated in order.
  const std::size_t n = x.size();
  const int threads = threads_for(n, 2048);
  per_thread_.resize(static_cast<std::size_t>(threads));
  partners_.resize(static_cast<std::size_t>(threads));
  parallel_region(threads, [&](int t) {
    PairList& out = per_thread_[static_cast<std::size_t>(t)];
    out.first.clear();
    out.second.clear();
    const Block block = block_of(n, t, threads);
    for (std::size_t i = block.begin; i < block.end; ++i)
      scan_particle(static_cast<std::uint32_t>(i), n_owned, out, partners_[static_cast<std::size_t>(t)]);
  });
  concatenate(per_thread_, pairs);
}

void CellPairSearch::scan_particle(std::uint32_t i, std::size_t n_owned, PairList& out,
                                   std::vector<std::uint32_t>& partners) const {
  const int level = level_of_[i];
  const Level& grid = levels_[static_cast<std::size_t>(level)];
  const std::uint32_t a = slot_of_[i];
  const std::size_t cell = cell_of_[i];
  const Vec3 xi = grid.member_x[a];
  const double reach_i = grid.member_reach[a];
  const bool i_ghost = i >= n_owned;
  const Vec3* px = grid.member_x.data();
  const double* preach = grid.member_reach.data();
  const std::uint32_t* members = grid.members.data();
  // Partners are written without a branch (every candidate is stored, the count advances only for
  // a true partner): whether a candidate is inside is a coin toss the branch predictor loses.
  std::size_t found = 0;
  auto room_for = [&](std::size_t candidates) {
    if (partners.size() < found + candidates) partners.resize(2 * (found + candidates) + 64);
  };
  auto same_level = [&](std::uint32_t b_begin, std::uint32_t b_end) {
    room_for(b_end - b_begin);
    std::uint32_t* slot = partners.data();
    for (std::uint32_t b = b_begin; b < b_end; ++b) {
      const std::uint32_t j = members[b];
      const double reach = std::max(reach_i, preach[b]);
      const bool inside = (xi - px[b]).squaredNorm() < reach * reach;
      slot[found] = j;
      found += inside & !(i_ghost & (j >= n_owned));
    }
  };
  // Same cell, later particles.
  same_level(a + 1, grid.cell_start[cell + 1]);
  // Forward cells of the same level: the rows along x of the half space (dz > 0, or dz = 0 and
  // dy > 0, or the cell's own row beyond it), each cut to the x range a partner within the level's
  // largest reach can occupy.
  const int cx = static_cast<int>(cell % static_cast<std::size_t>(grid.dims[0]));
  const int cy = static_cast<int>((cell / static_cast<std::size_t>(grid.dims[0])) % static_cast<std::size_t>(grid.dims[1]));
  const int cz = static_cast<int>(cell / (static_cast<std::size_t>(grid.dims[0]) * grid.dims[1]));
  const int span = grid.span;
  // In cell units: f = the particle's offset inside its cell in [0, 1), the gap to a cell d rows
  // away is d - f ahead, |d| - 1 + f behind. A hair above the reach, so that the rounding of cell
  // bounds never drops a partner.
  const double prune = grid.reach_max * grid.inv_cell * (1.0 + 1e-9);
  const double prune2 = prune * prune;
  const double fx = (xi[0] - grid.lower[0]) * grid.inv_cell - cx;
  const double fy = (xi[1] - grid.lower[1]) * grid.inv_cell - cy;
  const double fz = (xi[2] - grid.lower[2]) * grid.inv_cell - cz;
  auto gap = [](int d, double f) { return d > 0 ? d - f : (d < 0 ? -d - 1 + f : 0.0); };
  const int shift = span + 2;  // makes the truncated values below positive: int() is then floor()
  for (int dz = 0; dz <= span; ++dz) {
    const int nz = cz + dz;
    if (nz >= grid.dims[2]) break;
    const double gz = gap(dz, fz);
    for (int dy = dz == 0 ? 0 : -span; dy <= span; ++dy) {
      const int ny = cy + dy;
      if (ny < 0) continue;
      if (ny >= grid.dims[1]) break;
      const double gy = gap(dy, fy);
      const double gyz2 = gy * gy + gz * gz;
      if (gyz2 >= prune2) continue;
      const double half_width = std::sqrt(prune2 - gyz2);
      int x_lo = cx + static_cast<int>(fx - half_width + shift) - shift;
      int x_hi = cx + static_cast<int>(fx + half_width + shift) - shift;
      x_lo = std::max({x_lo, cx - span, 0});
      x_hi = std::min({x_hi, cx + span, grid.dims[0] - 1});
      if (dz == 0 && dy == 0) x_lo = std::max(x_lo, cx + 1);
      if (x_lo > x_hi) continue;
      same_level(grid.cell_start[grid.index(x_lo, ny, nz)], grid.cell_start[grid.index(x_hi, ny, nz) + 1]);
    }
  }
  // Lower levels: i has the larger reach, so it owns these pairs; scan the rows of the lower grid
  // that meet the ball of radius R_i.
  const double reach2 = reach_i * reach_i;
  for (int l = 0; l < level; ++l) {
    const Level& fine = levels_[static_cast<std::size_t>(l)];
    if (fine.count == 0) continue;
    std::array<int, 3> lo{}, hi{};
    bool outside = false;
    for (int ax = 0; ax < 3; ++ax) {
      lo[ax] = clamp_cell((xi[ax] - reach_i - fine.lower[ax]) * fine.inv_cell, -1, fine.dims[ax]);
      hi[ax] = clamp_cell((xi[ax] + reach_i - fine.lower[ax]) * fine.inv_cell, -1, fine.dims[ax]);
      if (hi[ax] < 0 || lo[ax] >= fine.dims[ax]) outside = true;
      lo[ax] = std::max(lo[ax], 0);
      hi[ax] = std::min(hi[ax], fine.dims[ax] - 1);
    }
    if (outside) continue;
    const Vec3* fine_x = fine.member_x.data();
    const std::uint32_t* fine_members = fine.members.data();
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        // One row of cells is one contiguous run of members.
        const std::uint32_t row_begin = fine.cell_start[fine.index(lo[0], y, z)];
        const std::uint32_t row_end = fine.cell_start[fine.index(hi[0], y, z) + 1];
        room_for(row_end - row_begin);
        std::uint32_t* slot = partners.data();
        for (std::uint32_t b = row_begin; b < row_end; ++b) {
          const std::uint32_t j = fine_members[b];
          slot[found] = j;
          found += ((xi - fine_x[b]).squaredNorm() < reach2) & !(i_ghost & (j >= n_owned));
        }
      }
  }
  out.first.insert(out.first.end(), found, i);
  out.second.insert(out.second.end(), partners.begin(), partners.begin() + static_cast<std::ptrdiff_t>(found));
}

void map_self_images(PairList& pairs, std::span<const Vec3> x, std::size_t n_owned, std::vector<std::uint32_t> image_owner) {
  pairs.image_owner = std::move(image_owner);
  if (pairs.image_owner.empty()) return;
  // The shift of an image relative to its owner is a sum of box widths: its sign per axis is
  // exact even though the image's position was rounded.
  auto shift_is_positive = [&](std::uint32_t image, std::uint32_t owner) {
    const Vec3 shift = x[image] - x[owner];
    for (int a = 0; a < 3; ++a) {
      if (shift[a] > 0.0) return true;
      if (shift[a] < 0.0) return false;
    }
    return false;
  };
  std::size_t kept = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::uint32_t a = pairs.first[k], b = pairs.second[k];
    const std::uint32_t ra = pairs.receiver(a, n_owned), rb = pairs.receiver(b, n_owned);
    bool keep = true;
    if (ra != PairList::kNotAnImage && rb != PairList::kNotAnImage && (a >= n_owned) != (b >= n_owned)) {
      // One owned member and one image of an owned particle: keep the twin with the smaller owner
      // first, or for a particle and its own image the positive shift.
      const std::uint32_t owned = a < n_owned ? a : b;
      const std::uint32_t image = a < n_owned ? b : a;
      const std::uint32_t image_of = pairs.receiver(image, n_owned);
      keep = owned < image_of || (owned == image_of && shift_is_positive(image, owned));
    }
    if (!keep) continue;
    pairs.first[kept] = a;
    pairs.second[kept] = b;
    ++kept;
  }
  pairs.first.resize(kept);
  pairs.second.resize(kept);
}

void find_pairs(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
                double kernel_extent, PairList& pairs) {
  CellPairSearch search;
  search.find(positions, smoothing_lengths, n_owned, kernel_extent, pairs);
}

void find_pairs_brute_force(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                            std::size_t n_owned, double kernel_extent, PairList& pairs) {
  pairs.first.clear();
  pairs.second.clear();
  for (std::size_t i = 0; i < positions.size(); ++i) {
    for (std::size_t j = i + 1; j < positions.size(); ++j) {
      if (i >= n_owned && j >= n_owned) continue;
      const double radius = kernel_extent * std::max(smoothing_lengths[i], smoothing_lengths[j]);
      if ((positions[i] - positions[j]).squaredNorm() < radius * radius) {
        pairs.first.push_back(static_cast<std::uint32_t>(i));
        pairs.second.push_back(static_cast<std::uint32_t>(j));
      }
    }
  }
}

std::size_t select_interacting_pairs(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                                     std::size_t n_owned, double kernel_extent, const PairList& listed,
                                     PairList& interacting) {
  // The same cut-off the sweeps apply to a listed pair (pair_loop.hpp), as a list of its own.
  interacting.first.resize(listed.size());
  interacting.second.resize(listed.size());
  std::size_t kept = 0, owned_links = 0;
  for (std::size_t k = 0; k < listed.size(); ++k) {
    const std::uint32_t i = listed.first[k], j = listed.second[k];
    const double reach = kernel_extent * std::max(smoothing_lengths[i], smoothing_lengths[j]);
    if ((positions[i] - positions[j]).squaredNorm() >= reach * reach) continue;
    interacting.first[kept] = i;
    interacting.second[kept] = j;
    ++kept;
    owned_links += (i < n_owned) + (j < n_owned);
  }
  interacting.first.resize(kept);
  interacting.second.resize(kept);
  return owned_links;
}

void SkinReference::record(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                           std::size_t n_owned) {
  positions_.assign(positions.begin(), positions.begin() + static_cast<std::ptrdiff_t>(n_owned));
  smoothing_lengths_.assign(smoothing_lengths.begin(),
                            smoothing_lengths.begin() + static_cast<std::ptrdiff_t>(n_owned));
}

// When is a list built with a skin still complete? (e = kernel extent, s = skin.)
// At the build every pair with r0_ij < (1 + s) e H0_ij was listed, H0_ij = max(h0_i, h0_j); the
// halo was built with the same reach, so every listed pair's partner is present as a ghost. Since
// then particle k has moved by d_k = |x_k - x0_k| and grown its h by g_k = max(0, h_k - h0_k).
// A pair that was NOT listed has r0_ij >= (1 + s) e H0_ij, so now
//   r_ij >= r0_ij - d_i - d_j >= (1 + s) e H0_ij - d_i - d_j,
//   max(h_i, h_j) <= max(h0_i + g_i, h0_j + g_j) <= H0_ij + g_i + g_j.
// It is still outside the true support (r_ij >= e max(h_i, h_j)) whenever
//   (d_i + e g_i) + (d_j + e g_j) <= s e H0_ij.
// Because h0_i <= H0_ij and h0_j <= H0_ij, a sufficient condition that involves one particle at
// a time is, for every particle k (owned on any rank; ghosts are owned somewhere):
//   d_k + e g_k <= s e h0_k / 2.
// This is LAMMPS's "rebuild when a particle moved more than half the skin" with the skin scaled
// by each particle's own support and charged for the growth of its h. Shrinking h costs nothing:
// the true support only gets smaller. The test below rebuilds as soon as one particle breaks it.
bool SkinReference::exceeded(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                             std::size_t n_owned, double kernel_extent, double skin) const {
  if (n_owned != positions_.size()) return true;
  // A hair below the bound, so that round-off in the distances never decides a borderline pair.
  const double share = 0.5 * skin * kernel_extent * (1.0 - 1e-12);
  for (std::size_t k = 0; k < n_owned; ++k) {
    const double growth = std::max(0.0, smoothing_lengths[k] - smoothing_lengths_[k]);
    const double budget = share * smoothing_lengths_[k] - kernel_extent * growth;
    if (budget < 0.0) return true;
    if ((positions[k] - positions_[k]).squaredNorm() > budget * budget) return true;
  }
  return false;
}

}  // namespace deflect::solver
