// Pair search with cell-linked lists on a hierarchy of cell sizes.
//
// Why not a k-d tree (nanoflann, the previous search): it was rebuilt and queried every list build
// and cost a third of a step; a fixed-radius search on a grid needs no tree, no per-query result
// set and no sort, and its cost per particle is a fixed stencil (LAMMPS bins, SWIFT cells).
//
// Levels. Each particle's search radius R_i = extent h_i puts it on level L_i, the smallest L
// with cell size c_L = R_min 2^L >= R_i. A graded target (h growing 4x outward) thus has 2-3
// levels, each binned on a grid of its own size, and no particle scans cells sized for another.
//
// Only owned particles scan: a ghost needs no pair but those with owned particles, and in a narrow
// periodic box (the shock tube's 8 x 8 cross-section) the ghosts outnumber the owned particles
// several times over. Each level bins its owned particles and its ghosts separately, on the same
// grid. A pair is recorded once, by an owned member i:
//   - two owned particles of one level: from a half stencil (i's own cell with the particles after
//     it, and the cells of the half space ahead of it), cut-off max(R_i, R_j);
//   - two owned particles of different levels: from the member on the higher level (the larger R,
//     hence the larger h), which scans the lower level's grid over its own R_i;
//   - an owned particle and a ghost: from the owned one, over the ghosts of its own level in the
//     full stencil, of the lower levels within R_i and of the higher levels within their largest
//     reach; cut-off max(R_i, R_g).
// Pairs of two ghosts are never formed.
//
// Cells are half the level's largest reach wide; each particle scans the rows of cells of its
// stencil, on a level of full cells each row cut to the x range its ball can reach (rows of a grid
// are contiguous in the cell-ordered copies of positions, so a scan is a sweep through memory).
//
// Determinism: particles are scanned in index order, cells within a level in grid order and
// particles within a cell in index order (a stable counting sort), so the list is a function of
// the positions alone; threads take contiguous blocks of particles and their lists are
// concatenated in block order: the same list for any thread count.
#include "deflect/solver/neighbours.hpp"

#include "deflect/solver/parallel.hpp"
#include "neighbour_candidates.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace deflect::solver {

namespace {

using detail::Candidate;
using detail::collect_partners;

/// floor(coordinate) as a cell index, clamped in floating point first (no overflow on a far point).
inline int clamp_cell(double coordinate, int lo, int hi) {
  return static_cast<int>(std::clamp(std::floor(coordinate), static_cast<double>(lo), static_cast<double>(hi)));
}

/// Whether the shift of periodic image `image` from its owner is lexicographically positive. The
/// shift is a sum of box widths: its sign per axis is exact even though the image's position was
/// rounded.
bool shift_is_positive(std::span<const Vec3> x, std::uint32_t image, std::uint32_t owner) {
  const Vec3 shift = x[image] - x[owner];
  for (int a = 0; a < 3; ++a) {
    if (shift[a] > 0.0) return true;
    if (shift[a] < 0.0) return false;
  }
  return false;
}

/// The threads' lists one after the other, in thread order: thread t copies its own part to its
/// place (a serial copy of the whole list was a pass of the master thread while the others
/// waited). One list is swapped in, not copied; the old storage becomes that thread's buffer.
void concatenate(std::span<PairList> parts, PairList& out) {
  if (parts.size() == 1) {
    out.first.swap(parts[0].first);
    out.second.swap(parts[0].second);
    return;
  }
  std::vector<std::size_t> offset(parts.size() + 1, 0);
  for (std::size_t t = 0; t < parts.size(); ++t) offset[t + 1] = offset[t] + parts[t].size();
  out.first.resize(offset.back());
  out.second.resize(offset.back());
  parallel_region(static_cast<int>(parts.size()), [&](int t) {
    const PairList& part = parts[static_cast<std::size_t>(t)];
    const auto at = static_cast<std::ptrdiff_t>(offset[static_cast<std::size_t>(t)]);
    std::copy(part.first.begin(), part.first.end(), out.first.begin() + at);
    std::copy(part.second.begin(), part.second.end(), out.second.begin() + at);
  });
}

}  // namespace

void CellPairSearch::bin(std::span<const Vec3> x, std::span<const double> h, std::size_t n_owned,
                         double kernel_extent) {
  const std::size_t n = x.size();
  // Every pass runs on the threads over the same contiguous blocks of particles; the counting
  // sort's per-thread counts are turned into per-thread cursors, so that each cell's members are
  // in index order exactly as a serial stable sort leaves them.
  const int threads = threads_for(n, 2048);
  const double r_min = parallel_min(n, [&](std::size_t i) { return kernel_extent * h[i]; },
                                    std::numeric_limits<double>::infinity());
  level_of_.resize(n);
  const double deepest = -parallel_min(n, [&](std::size_t i) {
    // The smallest L with R_min 2^L >= R_i (the loops correct log2's rounding at exact powers).
    const double reach = kernel_extent * h[i];
    int level = std::clamp(static_cast<int>(std::ceil(std::log2(reach / r_min))), 0, 60);
    while (level > 0 && r_min * std::ldexp(1.0, level - 1) >= reach) --level;
    while (level < 60 && r_min * std::ldexp(1.0, level) < reach) ++level;
    level_of_[i] = static_cast<std::uint8_t>(level);
    return -static_cast<double>(level);
  }, 0.0);
  const auto levels = static_cast<std::size_t>(n == 0 ? 0 : deepest + 1);
  levels_.resize(levels);

  // Each level's and bins' boxes, counts and largest reach: per-thread partials, merged in thread
  // order (min, max and counts are exact in any order).
  struct Extent {
    Vec3 lower = Vec3::Constant(std::numeric_limits<double>::infinity());
    Vec3 upper = Vec3::Constant(-std::numeric_limits<double>::infinity());
    std::size_t count = 0;
    void add(const Vec3& p) {
      lower = lower.cwiseMin(p);
      upper = upper.cwiseMax(p);
      ++count;
    }
    void merge(const Extent& o) {
      lower = lower.cwiseMin(o.lower);
      upper = upper.cwiseMax(o.upper);
      count += o.count;
    }
  };
  struct LevelExtent {
    Extent all, owned, ghosts;
    double reach_max = 0.0;
    void merge(const LevelExtent& o) {
      all.merge(o.all);
      owned.merge(o.owned);
      ghosts.merge(o.ghosts);
      reach_max = std::max(reach_max, o.reach_max);
    }
  };
  const std::vector<LevelExtent> extents = parallel_reduce(
      n, std::vector<LevelExtent>(levels),
      [&](std::size_t i, std::vector<LevelExtent>& mine) {
        LevelExtent& e = mine[level_of_[i]];
        e.all.add(x[i]);
        (i < n_owned ? e.owned : e.ghosts).add(x[i]);
        e.reach_max = std::max(e.reach_max, kernel_extent * h[i]);
      },
      [](std::vector<LevelExtent>& total, const std::vector<LevelExtent>& part) {
        for (std::size_t l = 0; l < total.size(); ++l) total[l].merge(part[l]);
      },
      2048);
  for (std::size_t l = 0; l < levels; ++l) {
    const LevelExtent& e = extents[l];
    Level& grid = levels_[l];
    grid.lower = e.all.lower;
    grid.upper = e.all.upper;
    grid.count = e.all.count;
    grid.reach_max = e.reach_max;
    grid.owned.count = e.owned.count;
    grid.owned.lower = e.owned.lower;
    grid.owned.upper = e.owned.upper;
    grid.ghosts.count = e.ghosts.count;
    grid.ghosts.lower = e.ghosts.lower;
    grid.ghosts.upper = e.ghosts.upper;
  }
  for (auto& grid : levels_) {
    // Cells of half the level's largest reach: the stencil then reaches two cells each way and
    // scans ~(2.5 R)^3 / 2 of volume per particle instead of (3 R)^3 / 2 with cells of R (LAMMPS
    // bins at half the cut-off for the same reason).
    grid.cell = 0.5 * grid.reach_max;
    if (grid.count == 0) {
      grid.owned.cell_start.assign(1, 0);
      grid.ghosts.cell_start.assign(1, 0);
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
    // Sized only: the counting sort below writes every entry (zeroing ~8 cells per particle was a
    // serial pass of its own at every rebuild).
    const std::size_t cells = static_cast<std::size_t>(grid.dims[0]) * grid.dims[1] * grid.dims[2];
    grid.owned.cell_start.resize(cells + 1);
    grid.ghosts.cell_start.resize(grid.ghosts.count == 0 ? 1 : cells + 1);
    grid.owned.cell_start[0] = grid.ghosts.cell_start[0] = 0;
  }

  // Stable counting sort of every particle into its level's cells. The cells of all levels' owned
  // and ghost bins are numbered one after the other (key_base_: the first key of level l's owned
  // bins at 2 l, of its ghosts at 2 l + 1).
  key_base_.assign(2 * levels + 1, 0);
  for (std::size_t l = 0; l < levels; ++l) {
    key_base_[2 * l + 1] = key_base_[2 * l] + levels_[l].owned.cell_start.size() - 1;
    key_base_[2 * l + 2] = key_base_[2 * l + 1] + levels_[l].ghosts.cell_start.size() - 1;
  }
  const std::size_t keys = key_base_.back();
  cell_of_.resize(n);
  slot_of_.resize(n_owned);
  if (cursor_.size() < static_cast<std::size_t>(threads)) cursor_.resize(static_cast<std::size_t>(threads));
  auto key_of = [&](std::size_t i) { return key_base_[2 * level_of_[i] + (i < n_owned ? 0 : 1)] + cell_of_[i]; };
  parallel_region(threads, [&](int t) {
    auto& count = cursor_[static_cast<std::size_t>(t)];
    count.assign(keys, 0);
    const Block block = block_of(n, t, threads);
    for (std::size_t i = block.begin; i < block.end; ++i) {
      const Level& grid = levels_[level_of_[i]];
      const auto c = grid.coordinates(x[i]);
      cell_of_[i] = static_cast<std::uint32_t>(grid.index(c[0], c[1], c[2]));
      ++count[key_of(i)];
    }
  });
  // Per key: the threads' counts become their offsets within the cell, the total the cell's size.
  key_count_.resize(keys);
  parallel_for(keys, [&](std::size_t key) {
    std::uint32_t running = 0;
    for (int t = 0; t < threads; ++t) {
      std::uint32_t& c = cursor_[static_cast<std::size_t>(t)][key];
      const std::uint32_t mine = c;
      c = running;
      running += mine;
    }
    key_count_[key] = running;
  });
  for (std::size_t l = 0; l < levels; ++l) {
    Level& grid = levels_[l];
    for (int kind = 0; kind < 2; ++kind) {
      Bins& bins = kind == 0 ? grid.owned : grid.ghosts;
      auto& start = bins.cell_start;
      const std::uint32_t* size = key_count_.data() + key_base_[2 * l + static_cast<std::size_t>(kind)];
      for (std::size_t c = 1; c < start.size(); ++c) start[c] = start[c - 1] + size[c - 1];
      bins.members.resize(bins.count);
      bins.x.resize(bins.count);
      bins.y.resize(bins.count);
      bins.z.resize(bins.count);
      bins.reach.resize(bins.count);
    }
    std::size_t occupied = 0;
    const std::uint32_t* size = key_count_.data() + key_base_[2 * l];
    for (std::size_t c = 0; c + 1 < grid.owned.cell_start.size(); ++c) occupied += size[c] != 0;
    // Cutting a row to the x range the ball reaches costs a square root per row and saves the
    // candidates at the row's ends: worth it for full cells (the shock tube: ~12 particles a cell),
    // not for sparse ones (impact3d: ~3), where testing a few more candidates 8 at a time is cheaper.
    grid.prune_rows = grid.owned.count > 6 * std::max<std::size_t>(occupied, 1);
  }
  // Each particle's slot (its cell's start, the earlier threads' members of the cell, then its
  // own place among this thread's) and its copy into the slot.
  parallel_region(threads, [&](int t) {
    auto& cursor = cursor_[static_cast<std::size_t>(t)];
    const Block block = block_of(n, t, threads);
    for (std::size_t i = block.begin; i < block.end; ++i) {
      Level& grid = levels_[level_of_[i]];
      const bool owned = i < n_owned;
      Bins& bins = owned ? grid.owned : grid.ghosts;
      const std::uint32_t slot = bins.cell_start[cell_of_[i]] + cursor[key_of(i)]++;
      if (owned) slot_of_[i] = slot;
      bins.members[slot] = static_cast<std::uint32_t>(i);
      bins.x[slot] = x[i][0];
      bins.y[slot] = x[i][1];
      bins.z[slot] = x[i][2];
      bins.reach[slot] = kernel_extent * h[i];
    }
  });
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
  find(x, h, n_owned, kernel_extent, pairs, {});
}

void CellPairSearch::find(std::span<const Vec3> x, std::span<const double> h, std::size_t n_owned,
                          double kernel_extent, PairList& pairs, std::span<const std::uint32_t> image_owner) {
  find(x, h, n_owned, kernel_extent, pairs, image_owner, {});
}

void CellPairSearch::find(std::span<const Vec3> x, std::span<const double> h, std::size_t n_owned,
                          double kernel_extent, PairList& pairs, std::span<const std::uint32_t> image_owner,
                          std::span<const std::int64_t> ids) {
  const Scan scan{x, n_owned, image_owner, ids};
  pairs.image_owner.assign(image_owner.begin(), image_owner.end());
  pairs.ghost_slots = 0;  // the caller's to set, with the return of the ghosts' sums
  pairs.return_ghost_sums = nullptr;
  if (!simd_chosen_) {
    simd_ = pair::best_simd_level();
    simd_chosen_ = true;
  }
  bin(x, h, n_owned, kernel_extent);
  // Owned particles are scanned in index order (the Morton order of the domain), so that
  // consecutive pairs touch nearby particles; each thread takes a contiguous block of particles and
  // the blocks' lists are concatenated in order.
  const int threads = threads_for(n_owned, 2048);
  per_thread_.resize(static_cast<std::size_t>(threads));
  partners_.resize(static_cast<std::size_t>(threads));
  parallel_region(threads, [&](int t) {
    PairList& out = per_thread_[static_cast<std::size_t>(t)];
    out.first.clear();
    out.second.clear();
    const Block block = block_of(n_owned, t, threads);
    for (std::size_t i = block.begin; i < block.end; ++i)
      scan_particle(static_cast<std::uint32_t>(i), scan, out, partners_[static_cast<std::size_t>(t)]);
  });
  concatenate(std::span(per_thread_).first(static_cast<std::size_t>(threads)), pairs);
}

void CellPairSearch::scan_particle(std::uint32_t i, const Scan& scan, PairList& out,
                                   std::vector<std::uint32_t>& partners) const {
  const int level = level_of_[i];
  const Level& grid = levels_[static_cast<std::size_t>(level)];
  const std::uint32_t a = slot_of_[i];
  const std::size_t cell = cell_of_[i];
  const Candidate probe{grid.owned.x[a], grid.owned.y[a], grid.owned.z[a], grid.owned.reach[a]};
  // The candidates come as runs of contiguous members (one per cell row); all of them are tested in
  // one call, with the instruction set picked for the host.
  static thread_local std::vector<detail::CandidateRun> runs;
  runs.clear();
  std::size_t candidates = 0;
  auto collect = [&](const Bins& bins, std::uint32_t begin, std::uint32_t end) {
    if (begin >= end) return;
    runs.push_back({bins.x.data(), bins.y.data(), bins.z.data(), bins.reach.data(), bins.members.data(), begin, end});
    candidates += end - begin;
  };
  // The rows along x of the level's stencil: the half space ahead (dz > 0, or dz = 0 and dy > 0, or
  // the cell's own row beyond it) or the whole stencil, each cut to the x range a partner within
  // the level's largest reach can occupy.
  const int cx = static_cast<int>(cell % static_cast<std::size_t>(grid.dims[0]));
  const int cy = static_cast<int>((cell / static_cast<std::size_t>(grid.dims[0])) % static_cast<std::size_t>(grid.dims[1]));
  const int cz = static_cast<int>(cell / (static_cast<std::size_t>(grid.dims[0]) * grid.dims[1]));
  const int span = grid.span;
  // In cell units: f = the particle's offset inside its cell in [0, 1), the gap to a cell d rows
  // away is d - f ahead, |d| - 1 + f behind. A hair above the reach, so that the rounding of cell
  // bounds never drops a partner.
  const double prune = grid.reach_max * grid.inv_cell * (1.0 + 1e-9);
  const double prune2 = prune * prune;
  const double fx = (probe.x - grid.lower[0]) * grid.inv_cell - cx;
  const double fy = (probe.y - grid.lower[1]) * grid.inv_cell - cy;
  const double fz = (probe.z - grid.lower[2]) * grid.inv_cell - cz;
  auto gap = [](int d, double f) { return d > 0 ? d - f : (d < 0 ? -d - 1 + f : 0.0); };
  const int shift = span + 2;  // makes the truncated values below positive: int() is then floor()
  auto stencil_rows = [&](const Bins& bins, bool half) {
    for (int dz = half ? 0 : -span; dz <= span; ++dz) {
      const int nz = cz + dz;
      if (nz < 0) continue;
      if (nz >= grid.dims[2]) break;
      const double gz = gap(dz, fz);
      for (int dy = half && dz == 0 ? 0 : -span; dy <= span; ++dy) {
        const int ny = cy + dy;
        if (ny < 0) continue;
        if (ny >= grid.dims[1]) break;
        const double gy = gap(dy, fy);
        const double gyz2 = gy * gy + gz * gz;
        if (gyz2 >= prune2) continue;
        int x_lo = std::max(cx - span, 0);
        int x_hi = std::min(cx + span, grid.dims[0] - 1);
        if (grid.prune_rows) {
          const double half_width = std::sqrt(prune2 - gyz2);
          x_lo = std::max(x_lo, cx + static_cast<int>(fx - half_width + shift) - shift);
          x_hi = std::min(x_hi, cx + static_cast<int>(fx + half_width + shift) - shift);
        }
        if (half && dz == 0 && dy == 0) x_lo = std::max(x_lo, cx + 1);
        if (x_lo > x_hi) continue;
        collect(bins, bins.cell_start[grid.index(x_lo, ny, nz)], bins.cell_start[grid.index(x_hi, ny, nz) + 1]);
      }
    }
  };
  // The rows of another level's grid that meet the ball of `radius` around i.
  auto ball_rows = [&](const Level& other, const Bins& bins, double radius) {
    if (!bins.near(probe.x, probe.y, probe.z, radius)) return;
    const double xi[3] = {probe.x, probe.y, probe.z};
    std::array<int, 3> lo{}, hi{};
    for (int ax = 0; ax < 3; ++ax) {
      lo[ax] = clamp_cell((xi[ax] - radius - other.lower[ax]) * other.inv_cell, -1, other.dims[ax]);
      hi[ax] = clamp_cell((xi[ax] + radius - other.lower[ax]) * other.inv_cell, -1, other.dims[ax]);
      if (hi[ax] < 0 || lo[ax] >= other.dims[ax]) return;
      lo[ax] = std::max(lo[ax], 0);
      hi[ax] = std::min(hi[ax], other.dims[ax] - 1);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        collect(bins, bins.cell_start[other.index(lo[0], y, z)], bins.cell_start[other.index(hi[0], y, z) + 1]);
  };
  // Owned partners of the same level: the own cell's later particles, then the half stencil.
  collect(grid.owned, a + 1, grid.owned.cell_start[cell + 1]);
  stencil_rows(grid.owned, true);
  // Ghosts of the same level: the whole stencil, unless no ghost is within reach (the halo of a
  // rank is a thin layer; most owned particles are far from it).
  if (grid.ghosts.near(probe.x, probe.y, probe.z, grid.reach_max)) stencil_rows(grid.ghosts, false);
  // Lower levels: i has the larger reach, so it owns these pairs, with owned and ghost partners.
  for (int l = 0; l < level; ++l) {
    const Level& fine = levels_[static_cast<std::size_t>(l)];
    ball_rows(fine, fine.owned, probe.reach);
    ball_rows(fine, fine.ghosts, probe.reach);
  }
  // Ghosts of higher levels: they have the larger reach but do not scan, so i takes these pairs.
  for (std::size_t l = static_cast<std::size_t>(level) + 1; l < levels_.size(); ++l) {
    const Level& coarse = levels_[l];
    ball_rows(coarse, coarse.ghosts, coarse.reach_max * (1.0 + 1e-9));
  }
  if (partners.size() < candidates + detail::kCollectSlack) partners.resize(2 * (candidates + detail::kCollectSlack));
  std::size_t found = collect_partners(simd_, probe, runs.data(), runs.size(), partners.data(), 0);
  if (!scan.image_owner.empty() || !scan.ids.empty()) {
    // map_self_images' rule for a pair of i and a ghost that is an image of an owned particle:
    // keep it when i is the smaller owner, or for i's own image when the shift is positive. A pair
    // with another rank's ghost is kept, with ids, on the rank evaluates_here names.
    std::size_t kept = 0;
    for (std::size_t k = 0; k < found; ++k) {
      const std::uint32_t b = partners[k];
      bool keep = true;
      if (b >= scan.n_owned) {
        const std::uint32_t owner =
            scan.image_owner.empty() ? PairList::kNotAnImage : scan.image_owner[b - scan.n_owned];
        if (owner != PairList::kNotAnImage) keep = i < owner || (i == owner && shift_is_positive(scan.positions, b, i));
        else if (!scan.ids.empty()) keep = evaluates_here(scan.ids[i], scan.ids[b]);
      }
      partners[kept] = b;
      kept += keep;
    }
    found = kept;
  }
  out.first.insert(out.first.end(), found, i);
  out.second.insert(out.second.end(), partners.begin(), partners.begin() + static_cast<std::ptrdiff_t>(found));
}

void map_self_images(PairList& pairs, std::span<const Vec3> x, std::size_t n_owned, std::vector<std::uint32_t> image_owner) {
  pairs.image_owner = std::move(image_owner);
  if (pairs.image_owner.empty()) return;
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
      keep = owned < image_of || (owned == image_of && shift_is_positive(x, image, owned));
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
  positions_.resize(n_owned);
  smoothing_lengths_.resize(n_owned);
  parallel_for(n_owned, [&](std::size_t k) {
    positions_[k] = positions[k];
    smoothing_lengths_[k] = smoothing_lengths[k];
  });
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
  const auto broken = [&](std::size_t k) {
    const double growth = std::max(0.0, smoothing_lengths[k] - smoothing_lengths_[k]);
    const double budget = share * smoothing_lengths_[k] - kernel_extent * growth;
    return budget < 0.0 || (positions[k] - positions_[k]).squaredNorm() > budget * budget;
  };
  return parallel_find_first(n_owned, broken) < n_owned;
}

}  // namespace deflect::solver
