#pragma once
// Pair search for variable smoothing lengths. A pair (i, j) interacts when
// r_ij < extent * max(h_i, h_j): that covers the gather kernel W(r, h_i), the scatter kernel
// W(r, h_j) and the symmetric W(r, (h_i + h_j)/2). Each pair is listed once; pairs of two ghosts
// are dropped (no owned particle needs them).
//
// A list searched with a larger reach, (1 + skin) * extent * max(h), stays complete for several
// steps (a Verlet list): SkinReference records the positions and smoothing lengths of the build
// and says when some particle may have brought a pair into the true support. Each evaluation
// hands the pair loops the whole list; the loop engine (pair_loop.hpp) skips the pairs beyond
// the support.
#include "deflect/solver/particles.hpp"
#include "deflect/solver/simd.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace deflect::solver {

struct PairList {
  std::vector<std::uint32_t> first;
  std::vector<std::uint32_t> second;
  /// Per ghost (index - n_owned): the owned particle it is a periodic image of on this same rank,
  /// or kNotAnImage. Empty when the rank holds no images of its own particles. A pair with such an
  /// image is listed once (map_self_images) and its sums go to the owner as to any owned member.
  std::vector<std::uint32_t> image_owner;
  static constexpr std::uint32_t kNotAnImage = 0xffffffffu;
  std::size_t size() const { return first.size(); }
  /// The owned particle that receives member `p`'s side of a pair: p itself if owned, the owner
  /// of a self-image, else kNotAnImage.
  std::uint32_t receiver(std::uint32_t p, std::size_t n_owned) const {
    if (p < n_owned) return p;
    return image_owner.empty() ? kNotAnImage : image_owner[p - n_owned];
  }

  /// Pairs across ranks evaluated once (newton_across_ranks): when return_ghost_sums is set, a pair
  /// of an owned particle and another rank's ghost is listed on one of the two ranks only
  /// (evaluates_here), that ghost receives its side of every sum in a slot of its own (its index
  /// in the store; ghost_slots: the number of ghosts), and return_ghost_sums(sums, bytes, merge),
  /// collective, called after every sweep on every rank, adds each of the ghost slots after the
  /// n_owned owned ones (sums: the accumulators, `bytes` each) into the sums of the particle on the
  /// rank that owns it, with merge(to, from). Unset, each rank lists and evaluates every pair of
  /// its owned particles, and another rank's ghost receives nothing.
  std::size_t ghost_slots = 0;
  std::function<void(void* sums, std::size_t bytes, void (*merge)(void*, const void*))> return_ghost_sums;
};

/// Which of the two ranks evaluates a pair of particles with global ids `own_id` (owned here)
/// and `ghost_id` (owned by another rank) when cross-rank pairs are evaluated once: the member
/// that one bit of a hash of the two ids names. The two ranks ask with the ids swapped and get
/// opposite answers, so every such pair is evaluated exactly once, and along any cut either rank
/// takes about half of the pairs. (The smaller id alone would give one rank all pairs of a
/// lattice cut between two blocks of consecutive ids; the parity of the ids, 56 % on a 16^3
/// lattice, because a lattice's neighbours sit at regular id offsets.)
inline bool evaluates_here(std::int64_t own_id, std::int64_t ghost_id) {
  const auto lo = static_cast<std::uint64_t>(own_id < ghost_id ? own_id : ghost_id);
  const auto hi = static_cast<std::uint64_t>(own_id < ghost_id ? ghost_id : own_id);
  // splitmix64's finaliser of a combination of both ids.
  std::uint64_t z = lo * 0x9E3779B97F4A7C15ull + hi;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  const bool smaller_evaluates = (z & 1u) != 0;
  return smaller_evaluates == (own_id < ghost_id);
}

/// Drops the mirror twin of every pair that joins a particle to a periodic image of a particle
/// of the same rank: (i, image of j shifted by s) and (j, image of i shifted by -s) are the same
/// interaction, kept once (i < j; i = j: the image with the lexicographically positive shift).
/// Sets pairs.image_owner from `image_owner` (per ghost; empty: no images).
void map_self_images(PairList& pairs, std::span<const Vec3> positions, std::size_t n_owned,
                     std::vector<std::uint32_t> image_owner);

/// Cell-linked lists on a hierarchy of cell sizes (one level per factor 2 of h), half stencil
/// within a level, owned particles and ghosts binned on the same grids; neighbours.cpp says how
/// each pair is found exactly once and why the order is deterministic. Only owned particles scan.
/// Keeps its bins and per-thread buffers between calls (no allocation per build once warm).
class CellPairSearch {
 public:
  /// The candidate test runs with the host's best instruction set, looked up at the first find
  /// (where a bad DEFLECT_SIMD fails the run, as it fails the pair sweeps); or with `simd`. The
  /// list is the same at every level.
  CellPairSearch() = default;
  explicit CellPairSearch(pair::SimdLevel simd) : simd_(simd), simd_chosen_(true) {}
  /// Every pair with r_ij < kernel_extent * max(h_i, h_j), each once, no ghost-ghost pair.
  void find(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
            double kernel_extent, PairList& pairs);
  /// The same list with the rank's own periodic images mapped as map_self_images maps them (the
  /// mirror twins dropped while each particle's partners are found, on the threads, instead of in
  /// a pass over the whole list afterwards) and pairs.image_owner set to `image_owner` (per ghost;
  /// empty: no images). Entry by entry the list map_self_images leaves.
  void find(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
            double kernel_extent, PairList& pairs, std::span<const std::uint32_t> image_owner);
  /// The same, keeping a pair of an owned particle and another rank's ghost (a ghost that is not
  /// a self-image) only where evaluates_here(ids[i], ids[ghost]) (`ids`: the global ids of owned
  /// particles and ghosts). The caller sets pairs.ghost_slots and pairs.return_ghost_sums.
  void find(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
            double kernel_extent, PairList& pairs, std::span<const std::uint32_t> image_owner,
            std::span<const std::int64_t> ids);
  /// Number of levels of the last find (for tests and statistics).
  std::size_t levels() const { return levels_.size(); }

 private:
  /// The owned particles or the ghosts of one level, sorted by cell (CSR), ascending within a
  /// cell, with their coordinates and reaches copied in that order (each row of cells is one
  /// contiguous run of memory, read as separate arrays so that the candidate test vectorises).
  struct Bins {
    std::size_t count = 0;
    std::vector<std::uint32_t> cell_start;  // offsets into members, one per cell + 1
    std::vector<std::uint32_t> members;     // particle indices
    std::vector<double> x, y, z;            // [m] their positions
    std::vector<double> reach;              // [m] their extent * h
    Vec3 lower = Vec3::Zero(), upper = Vec3::Zero();  // [m] their bounding box (empty bins: never read)
    /// Whether some member may lie within `radius` of p (false when the bins are empty). A hair
    /// wider, so that the rounding of the box never drops a partner.
    bool near(double px, double py, double pz, double radius) const {
      const double r = radius * (1.0 + 1e-9);
      return count > 0 && px > lower[0] - r && px < upper[0] + r && py > lower[1] - r && py < upper[1] + r &&
             pz > lower[2] - r && pz < upper[2] + r;
    }
  };
  struct Level {
    Vec3 lower = Vec3::Zero(), upper = Vec3::Zero();  // [m] bounding box of the level's particles
    double cell = 0.0, inv_cell = 0.0;                 // [m], [1/m]
    double reach_max = 0.0;                            // [m] largest extent*h on the level
    int span = 1;                                      // cells a partner can be away, per axis
    bool prune_rows = true;                            // cut each stencil row to the ball's x range
    std::array<int, 3> dims{1, 1, 1};
    std::size_t count = 0;
    Bins owned, ghosts;
    std::array<int, 3> coordinates(const Vec3& p) const;
    std::size_t index(int x, int y, int z) const {
      return (static_cast<std::size_t>(z) * dims[1] + static_cast<std::size_t>(y)) * dims[0] + static_cast<std::size_t>(x);
    }
  };
  void bin(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
           double kernel_extent);
  /// What scan_particle needs of the find beside the bins: every position (owned and ghosts), the
  /// owned count, the self-images' owners per ghost (empty: none), and the global ids where
  /// cross-rank pairs are listed once (empty: every pair is listed).
  struct Scan {
    std::span<const Vec3> positions;
    std::size_t n_owned;
    std::span<const std::uint32_t> image_owner;
    std::span<const std::int64_t> ids;
  };
  void scan_particle(std::uint32_t i, const Scan& scan, PairList& out, std::vector<std::uint32_t>& partners) const;

  pair::SimdLevel simd_ = pair::SimdLevel::sse2;
  bool simd_chosen_ = false;
  std::vector<Level> levels_;
  std::vector<std::uint8_t> level_of_;
  std::vector<std::uint32_t> cell_of_;  // cell index within the particle's level
  std::vector<std::uint32_t> slot_of_;  // position in its level's cell-ordered owned bins (owned only)
  // The counting sort's scratch: the first key of each level's owned and ghost cells, the cells'
  // sizes, and per thread its counts, then its cursors.
  std::vector<std::size_t> key_base_;
  std::vector<std::uint32_t> key_count_;
  std::vector<std::vector<std::uint32_t>> cursor_;
  std::vector<PairList> per_thread_;
  std::vector<std::vector<std::uint32_t>> partners_;  // per thread: one particle's candidates
};

/// One-shot CellPairSearch. `n_owned` separates owned particles from ghosts; `kernel_extent` is
/// the reach in units of h: extent * (1 + skin) for a reusable list.
void find_pairs(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
                double kernel_extent, PairList& pairs);

/// O(N^2) reference used by the tests.
void find_pairs_brute_force(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                            std::size_t n_owned, double kernel_extent, PairList& pairs);

/// Copies the pairs of `listed` inside the true support r_ij < extent * max(h_i, h_j) to
/// `interacting`, in the listed order, and returns the sum over owned particles of their
/// neighbour counts: the pairs and counts a sweep over `listed` sees (for tests and tools; the
/// time loop lets the sweeps filter the list themselves).
std::size_t select_interacting_pairs(std::span<const Vec3> positions, std::span<const double> smoothing_lengths,
                                     std::size_t n_owned, double kernel_extent, const PairList& listed,
                                     PairList& interacting);

/// The state a skin-built pair list was searched with, and the test that it is still complete.
class SkinReference {
 public:
  /// Records the first `n_owned` positions and smoothing lengths (those the list was built from).
  void record(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned);
  /// Whether some of the first `n_owned` particles has moved, or grown its h, by more than its
  /// share of the skin since record() (or the particle set changed). Local: the caller reduces it
  /// over ranks, since a ghost's motion is its owner's to test.
  bool exceeded(std::span<const Vec3> positions, std::span<const double> smoothing_lengths, std::size_t n_owned,
                double kernel_extent, double skin) const;
  bool empty() const { return positions_.empty(); }

 private:
  std::vector<Vec3> positions_;  // [m]
  std::vector<double> smoothing_lengths_;  // [m]
};

}  // namespace deflect::solver
