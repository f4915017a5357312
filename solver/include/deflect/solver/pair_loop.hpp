#pragma once
// The one pair-loop engine. Every pair sweep of the solver (summed density, velocity gradient,
// gas forces, solid forces) runs through for_each_pair: it owns the iteration over the pair
// list, the pair geometry (r_ij = x_i - x_j, r, h_ij), the cut-off, the symmetric scatter into
// owned particles only, and the threads. A sweep supplies a per-particle accumulator type and a
// pair function; the two-particle physics is a pure function of its own (pair/*.hpp).
//
// Threads: the list is cut into one contiguous block per thread; each thread sums the particles
// of its own range in place and the others' into a private buffer, which is merged per particle
// in thread order (PairAccumulators). No atomics: the sums are a function of the list and the
// thread count only (the thread count changes only the association of the partial sums, i.e.
// round-off), and one thread sums in list order exactly.
//
// Across ranks (PairList::return_ghost_sums): a pair of an owned particle and another rank's ghost is
// listed on one rank only; the ghost's side goes into a slot of its own, and after the threads'
// merge the engine hands those slots to pairs.return_ghost_sums, which adds them into the sums
// of their owners on the other ranks. A sweep then reads every owned particle's complete sums.
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/particles.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

namespace deflect::solver {

/// The geometry of one pair, computed once by the engine.
struct PairGeometry {
  std::size_t k = 0;  // the pair's place in the list
  std::uint32_t i = 0, j = 0;
  Vec3 r_ij = Vec3::Zero();  // [m] x_i - x_j
  double r2 = 0.0;           // [m^2]
  double r = 0.0;            // [m]
  double h_ij = 0.0;         // [m] (h_i + h_j) / 2, the symmetric kernel's h
};

/// What a sweep saw of the list: the pairs inside some member's kernel support
/// (r < extent max(h_i, h_j)) and the sum over owned particles of their neighbour counts. Every
/// sweep over the same list at the same positions counts the same, whatever its own cut-off.
struct PairCounts {
  std::size_t pairs = 0;
  std::size_t owned_links = 0;
};

/// Which pairs a sweep visits.
enum class Cutoff {
  symmetric,  // r < extent * (h_i + h_j)/2: the support of W(r, h_ij) (force and gradient sweeps)
  either,     // r < extent * max(h_i, h_j): every listed pair (gather sums with W(r, h_i), W(r, h_j))
};

/// Which particles are at a sync point. Default: all of them. With individual time steps
/// (time_bins.cpp) a pair is visited when a member, owned or ghost, is active (its exchange is
/// recorded for both, PairExchange), and only active owned members receive their side of the sums.
struct ActiveParticles {
  const std::uint8_t* flag = nullptr;  // per owned particle and ghost, 1 = active; nullptr = all active
  bool all() const { return flag == nullptr; }
  bool operator()(std::size_t i) const { return flag == nullptr || flag[i] != 0; }
};

/// The momentum and energy each visited pair exchanges, for integrators that apply a pair's impulse
/// to both members at once (time bins): a_i += m_j force, a_j -= m_i force, du_i += m_j energy_i,
/// du_j += m_i energy_j. Only the visited pairs are recorded, one record each with its place k in
/// the list, in the order of the list: a sub-step visits a few per cent of the pairs, and a slot
/// per listed pair (5 million on the 25 cm ladder rung, 200 MB) would have every sub-step clear
/// and scan them all and gather the visited few from far apart. The records are kept per block of
/// the list, the blocks a sweep's
/// threads take (block_of with threads_for(pairs, 8192), as for_each_thread_block splits), so each
/// thread appends to its own block and the record does not depend on the thread count.
struct PairExchange {
  struct Record {
    std::size_t k;  // the pair's place in the list
    Vec3 force;
    double energy_i, energy_j;
  };
  struct alignas(64) BlockRecords {  // a cache line apart: each thread appends to its own
    std::vector<Record> records;
  };
  // Before any sweep: one empty block (nothing exchanged).
  std::vector<BlockRecords> blocks = std::vector<BlockRecords>(1);
  std::vector<std::size_t> block_begin = {0};  // the first place of each block

  void prepare(std::size_t pairs) {
    const int threads = threads_for(pairs, 8192);
    if (blocks.size() < static_cast<std::size_t>(threads)) blocks.resize(static_cast<std::size_t>(threads));
    block_begin.resize(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) {
      blocks[static_cast<std::size_t>(t)].records.clear();
      block_begin[static_cast<std::size_t>(t)] = block_of(pairs, t, threads).begin;
    }
  }
  [[nodiscard]] int block_count() const { return static_cast<int>(block_begin.size()); }
  /// The records of the block that holds place k: a caller finds it once for a run of places of
  /// one block (a batch) and appends to it in list order.
  [[nodiscard]] std::vector<Record>& block_of_place(std::size_t k) {
    std::size_t b = block_begin.size() - 1;
    while (b > 0 && k < block_begin[b]) --b;
    return blocks[b].records;
  }
  void record(std::size_t k, const Vec3& f, double e_i, double e_j) { block_of_place(k).push_back({k, f, e_i, e_j}); }
  /// Every record, in list order (the blocks one after the other).
  [[nodiscard]] std::vector<Record> in_list_order() const {
    std::vector<Record> all;
    for (std::size_t b = 0; b < block_begin.size(); ++b) all.insert(all.end(), blocks[b].records.begin(), blocks[b].records.end());
    return all;
  }
};

/// Where a lone thread's sums go: every receiver's merged sums.
template <class Acc>
struct WholeRoute {
  static constexpr bool splits = false;
  Acc* own = nullptr;
  Acc* operator()(std::uint32_t r) const { return own + r; }
};

/// Where one of several threads' sums go: the owned particles of its range [lo, lo + width) are
/// summed in place into the merged sums (no other thread writes them), the others into the
/// thread's foreign buffer, whose written places are noted for the merge.
template <class Acc>
struct SplitRoute {
  static constexpr bool splits = true;
  Acc* own = nullptr;
  Acc* foreign = nullptr;
  std::uint32_t lo = 0, width = 0;
  std::uint8_t* noted = nullptr;  // per owned particle: 1 where foreign holds a sum
  Acc* operator()(std::uint32_t r) const {
    if (r - lo < width) return own + r;
    noted[r] = 1;
    return foreign + r;
  }
  /// Whether some member of `count` listed pairs lies outside the range. A receiver outside it
  /// comes only from such a member (an owned member is its own receiver; a ghost, always outside,
  /// has its image owner, its own slot or nobody), so a batch without one is summed as a lone
  /// thread sums. One pass over the batch's indices, in vector registers: with a select and a note
  /// per slot instead, the receiver loop of the batched gas and density sweeps took 14-23 % more
  /// samples (perf, Sedov).
  bool may_leave(const std::uint32_t* first, const std::uint32_t* second, std::size_t count) const {
    std::uint32_t outside = 0;
#pragma omp simd reduction(| : outside)
    for (std::size_t s = 0; s < count; ++s)
      outside |= static_cast<std::uint32_t>(first[s] - lo >= width) | static_cast<std::uint32_t>(second[s] - lo >= width);
    return outside != 0;
  }
  /// Sends each of `count` receivers (own + r, or nullptr) outside the range to the foreign buffer.
  void reroute(Acc** receivers, std::size_t count) const {
    for (std::size_t s = 0; s < count; ++s) {
      if (receivers[s] == nullptr) continue;
      const auto r = static_cast<std::uint32_t>(receivers[s] - own);
      if (r - lo < width) continue;
      receivers[s] = foreign + r;
      noted[r] = 1;
    }
  }
};

/// The accumulators of one sweep, kept between calls (no allocation per step). `Acc` is
/// default-constructible to the zero of its reduction and has merge(const Acc&), a commutative
/// per-component sum (or min / max).
///
/// With several threads and large sums (kSplitSums), each thread owns a contiguous range of owned particles (from the first
/// member at its block's start on): it sums those into their merged accumulators directly and
/// every other receiver into its foreign buffer; afterwards each thread adds the others' foreign
/// sums of its range, in thread order, and clears them. Only the range a thread owns is zeroed
/// and only noted foreign places are merged: before, every thread zeroed, and the merge read, a
/// whole buffer of every particle per sweep (4.7 MB each for the solid sums of a 37k-particle
/// run). With two threads the sums are the ones that merge formed (own + other = other + own);
/// with more, the association of the partial sums differs. Small sums keep the whole buffers.
template <class Acc>
class PairAccumulators {
 public:
  /// The merged accumulator of owned particle i after for_each_pair.
  const Acc& operator[](std::size_t i) const { return merged_[i]; }
  Acc& operator[](std::size_t i) { return merged_[i]; }

  /// Makes room for `threads` threads over `slots` receivers (the owned particles, then any
  /// ghost slots). Between sweeps every foreign buffer is zero and nothing is noted.
  void prepare(int threads, std::size_t slots) {
    if (merged_.size() != slots) {
      merged_.resize(slots);
      foreign_.clear();
    }
    while (foreign_.size() < static_cast<std::size_t>(threads)) foreign_.emplace_back();
  }
  /// A lone thread's route: all sums zeroed.
  WholeRoute<Acc> whole() {
    std::fill(merged_.begin(), merged_.end(), Acc{});
    return {merged_.data()};
  }
  /// Before a sweep on owned ranges (one thread): every foreign buffer sized, zero and nothing
  /// noted. A sweep that switched from whole buffers (kWholeBufferBytes: the same sums take either
  /// scheme as their number of slots crosses the limit) left its partial sums in them.
  void prepare_split(int threads) {
    const std::size_t n = merged_.size();
    for (int t = 0; t < threads; ++t) {
      Foreign& f = foreign_[static_cast<std::size_t>(t)];
      if (whole_used_ || f.sums.size() != n) f.sums.assign(n, Acc{});
      if (whole_used_ || f.noted.size() != n) f.noted.assign(n, 0);
    }
    whole_used_ = false;
  }
  /// Before a sweep on whole buffers (one thread): they will hold partial sums afterwards.
  void prepare_whole() { whole_used_ = true; }
  /// Thread t's route when it owns [lo, hi) (after prepare_split): its range zeroed.
  SplitRoute<Acc> split(int t, std::size_t lo, std::size_t hi) {
    Foreign& f = foreign_[static_cast<std::size_t>(t)];
    std::fill(merged_.begin() + static_cast<std::ptrdiff_t>(lo), merged_.begin() + static_cast<std::ptrdiff_t>(hi), Acc{});
    SplitRoute<Acc> route;
    route.own = merged_.data();
    route.foreign = f.sums.data();
    route.lo = static_cast<std::uint32_t>(lo);
    route.width = static_cast<std::uint32_t>(hi - lo);
    route.noted = f.noted.data();
    return route;
  }
  /// Thread t's own whole buffer (thread 0's is the merged sums), zeroed: the scheme for small
  /// accumulators (kSplitSums).
  WholeRoute<Acc> whole_buffer(int t) {
    if (t == 0) return whole();
    std::vector<Acc>& mine = foreign_[static_cast<std::size_t>(t)].sums;
    mine.assign(merged_.size(), Acc{});
    return {mine.data()};
  }
  /// Adds threads 1 .. threads-1's whole buffers into particle i's merged sums, in thread order.
  void merge_whole(std::size_t i, int threads) {
    for (int t = 1; t < threads; ++t) merged_[i].merge(foreign_[static_cast<std::size_t>(t)].sums[i]);
  }
  /// Sets the merged sums of [lo, hi) to every thread's noted foreign sums there, in thread order,
  /// and clears those: the ghost slots, which no thread owns.
  void merge_foreign(int threads, std::size_t lo, std::size_t hi) {
    std::fill(merged_.begin() + static_cast<std::ptrdiff_t>(lo), merged_.begin() + static_cast<std::ptrdiff_t>(hi), Acc{});
    for (int u = 0; u < threads; ++u) take_noted(foreign_[static_cast<std::size_t>(u)], lo, hi);
  }
  /// The merged sums of every slot, for the return of the ghost slots.
  Acc* data() { return merged_.data(); }
  /// Adds the other threads' noted foreign sums of [lo, hi) to the merged ones, in thread order,
  /// and clears them (thread t alone touches these places of every buffer now).
  void merge_range(int t, int threads, std::size_t lo, std::size_t hi) {
    for (int u = 0; u < threads; ++u) {
      if (u != t) take_noted(foreign_[static_cast<std::size_t>(u)], lo, hi);
    }
  }

 private:
  struct Foreign {
    std::vector<Acc> sums;
    std::vector<std::uint8_t> noted;
  };
  /// Adds one thread's noted foreign sums of [lo, hi) to the merged ones and clears them.
  void take_noted(Foreign& f, std::size_t lo, std::size_t hi) {
    for (std::size_t r = lo; r < hi; ++r) {
      if (f.noted[r] == 0) continue;
      merged_[r].merge(f.sums[r]);
      f.sums[r] = Acc{};
      f.noted[r] = 0;
    }
  }
  std::vector<Acc> merged_;
  std::vector<Foreign> foreign_;
  bool whole_used_ = false;  // the foreign buffers hold whole-buffer partial sums
};

/// Whether a sweep's threads split the particles into owned ranges (PairAccumulators) or each sum
/// into a whole buffer of every particle, merged per particle afterwards. The split saves zeroing
/// and merging whole buffers, which pays for large sums: impact3d on 2 threads (128-byte solid
/// sums) took 0.949 of the whole-buffer scheme's time (bench/compare_binaries.sh, 4 copies x 2).
/// For small ones the check of each batch's members for a receiver outside the
/// range costs more than it saves: 2 threads on the 10^5-particle Sedov blast (8- and 48-byte
/// density and gas sums) were 3.6-8 % slower in three builds.
template <class Acc>
inline constexpr bool kSplitSums = sizeof(Acc) >= 96;
/// Below this size of one whole buffer the whole buffers win for large sums too: zeroing and
/// merging a buffer that stays in a core's cache costs less than checking each batch for members
/// outside the range. The coarse inverse test (4,810 particles, 615 kB of solid sums) on 2 threads
/// took 0.95 of the split's stepping time with whole buffers (3 alternated pairs), where impact3d
/// (37k particles, 4.7 MB) takes 1.05 (the split's 0.949 above). With 2 threads both schemes
/// give the same bits.
inline constexpr std::size_t kWholeBufferBytes = std::size_t{1} << 20;
/// The limit the engine applies (kWholeBufferBytes): a test sets 0 to take the owned ranges for
/// large sums at any size, and restores it.
inline std::size_t& whole_buffer_limit() {
  static std::size_t limit = kWholeBufferBytes;
  return limit;
}

/// What both engines share: the list cut into one block per thread, body(block, route, seen) run
/// per thread (route: where the thread's sums go, seen: its counts), then the threads' foreign
/// sums merged in thread order (deterministic at a fixed thread count) and the counts totalled.
template <class Acc, class BlockFn>
PairCounts for_each_thread_block(const PairList& pairs, std::size_t n_owned, PairAccumulators<Acc>& acc,
                                 BlockFn&& body) {
  const std::size_t count = pairs.size();
  const std::size_t slots = n_owned + pairs.ghost_slots;
  const int threads = threads_for(count, 8192);
  acc.prepare(threads, slots);
  PairCounts total;
  if (threads == 1) {
    body(Block{0, count}, acc.whole(), total);
  } else {
    std::vector<PairCounts> counts(static_cast<std::size_t>(threads));
    auto whole_buffers = [&] {
      acc.prepare_whole();
      parallel_region(threads, [&](int t) {
        PairCounts seen;  // a local: the threads' counts share a cache line
        body(block_of(count, t, threads), acc.whole_buffer(t), seen);
        counts[static_cast<std::size_t>(t)] = seen;
      });
      parallel_for(slots, [&](std::size_t i) { acc.merge_whole(i, threads); });
    };
    if constexpr (!kSplitSums<Acc>) {
      whole_buffers();
    } else if (slots * sizeof(Acc) <= whole_buffer_limit()) {
      whole_buffers();
    } else {
      acc.prepare_split(threads);
      // Thread t owns the particles from the first member at its block's start (along a list grouped
      // by first member, the blocks' first members do not decrease; for any other list the ranges
      // are still disjoint, and the sums correct, with more of them foreign). Ghost slots belong to
      // no range: every thread's sums for them are foreign, added by the last thread.
      std::vector<std::size_t> range(static_cast<std::size_t>(threads) + 1, n_owned);
      range[0] = 0;
      for (int t = 1; t < threads; ++t) {
        const std::size_t start = block_of(count, t, threads).begin;
        const std::size_t first = start < count ? std::min<std::size_t>(pairs.first[start], n_owned) : n_owned;
        range[static_cast<std::size_t>(t)] = std::max(range[static_cast<std::size_t>(t) - 1], first);
      }
      parallel_region(threads, [&](int t) {
        const auto u = static_cast<std::size_t>(t);
        PairCounts seen;
        body(block_of(count, t, threads), acc.split(t, range[u], range[u + 1]), seen);
        counts[u] = seen;
      });
      parallel_region(threads, [&](int t) {
        const auto u = static_cast<std::size_t>(t);
        acc.merge_range(t, threads, range[u], range[u + 1]);
        if (t == threads - 1 && slots > n_owned) acc.merge_foreign(threads, n_owned, slots);
      });
    }
    for (const auto& c : counts) {
      total.pairs += c.pairs;
      total.owned_links += c.owned_links;
    }
  }
  // Whenever the list returns sums, also with no ghost slots here: the return is collective, and
  // another rank may hold ghosts where this one holds none.
  if (pairs.return_ghost_sums) {
    pairs.return_ghost_sums(acc.data(), sizeof(Acc), [](void* to, const void* from) {
      static_cast<Acc*>(to)->merge(*static_cast<const Acc*>(from));
    });
  }
  return total;
}

/// Per list member, the slot that receives its side of a pair: the particle itself if owned, the
/// owner of a periodic self-image, another rank's ghost itself where the list has ghost slots, or
/// nobody (kNone: another rank's ghost without ghost slots, or a receiver not at a sync point).
/// Formed once per sweep, so that both engines look each member's receiver up with one load
/// instead of the owned / image / active tests.
struct ReceiverTable {
  static constexpr std::uint32_t kNone = PairList::kNotAnImage;
  std::vector<std::uint32_t> index;  // owned particles, then the ghosts that are self-images or have slots
  void build(const PairList& pairs, std::size_t n_owned, ActiveParticles active) {
    index.resize(n_owned + std::max(pairs.image_owner.size(), pairs.ghost_slots));
    const std::size_t images = pairs.image_owner.size();
    const bool slots = pairs.ghost_slots > 0;
    parallel_for(index.size(), [&](std::size_t p) {
      if (p < n_owned) {
        index[p] = active(p) ? static_cast<std::uint32_t>(p) : kNone;
        return;
      }
      const std::uint32_t owner = p - n_owned < images ? pairs.image_owner[p - n_owned] : kNone;
      if (owner != kNone) index[p] = active(owner) ? owner : kNone;
      else index[p] = slots && active(p) ? static_cast<std::uint32_t>(p) : kNone;
    });
  }
  std::uint32_t operator()(std::uint32_t p) const { return p < index.size() ? index[p] : kNone; }
  /// The accumulator of member p's receiver along `route` (WholeRoute, SplitRoute), or nullptr.
  template <class Route>
  auto accumulator(std::uint32_t p, const Route& route) const -> decltype(route(0u)) {
    const std::uint32_t r = (*this)(p);
    return r == kNone ? nullptr : route(r);
  }
};

/// Visits every listed pair inside the cut-off: fn(geometry, acc_i, acc_j) with acc_i (acc_j)
/// the accumulator of i (j) if that particle is owned, else nullptr. Afterwards acc[i] holds each
/// owned particle's merged sum (only the active ones' sums when `active` selects some). `extent`
/// is the kernel support in units of h. The list may be a skin-enlarged (Verlet) list: pairs beyond the support are skipped here, at the cost of one
/// distance, rather than copied out by a separate filtering pass.
template <Cutoff cutoff, class Acc, class PairFn>
PairCounts for_each_pair(const PairList& pairs, std::span<const Vec3> x, std::span<const double> h,
                         std::size_t n_owned, double extent, PairAccumulators<Acc>& acc, PairFn&& fn,
                         ActiveParticles active = {}) {
  const double extent2 = extent * extent;
  const std::uint32_t* first = pairs.first.data();
  const std::uint32_t* second = pairs.second.data();
  ReceiverTable& receivers = thread_scratch<ReceiverTable>();
  receivers.build(pairs, n_owned, active);
  return for_each_thread_block(pairs, n_owned, acc, [&](Block block, const auto& out, PairCounts& seen) {
    PairGeometry g;
    for (std::size_t k = block.begin; k < block.end; ++k) {
      g.k = k;
      g.i = first[k];
      g.j = second[k];
      if (!active.all() && !(active(g.i) || active(g.j))) continue;  // no member at a sync point
      g.r_ij = x[g.i] - x[g.j];
      g.r2 = g.r_ij.squaredNorm();
      const double h_i = h[g.i], h_j = h[g.j];
      const double h_max = h_i > h_j ? h_i : h_j;
      const double reach = extent * h_max;
      if (g.r2 >= reach * reach) continue;  // outside both supports (the list's skin)
      Acc* acc_i = receivers.accumulator(g.i, out);
      Acc* acc_j = receivers.accumulator(g.j, out);
      ++seen.pairs;
      seen.owned_links += (acc_i != nullptr) + (acc_j != nullptr);
      g.h_ij = 0.5 * (h_i + h_j);
      if constexpr (cutoff == Cutoff::symmetric) {
        if (g.r2 >= extent2 * g.h_ij * g.h_ij) continue;
      }
      g.r = std::sqrt(g.r2);
      fn(g, acc_i, acc_j);
    }
  });
}

/// The batched form of for_each_pair<Cutoff::symmetric>, for pair functions evaluated several
/// pairs per instruction (pair/solid_pair_batch.hpp). The engine fills a `Batch` with up to
/// Batch::capacity listed pairs that have an active member (listed_i, listed_j and the list place
/// k of each slot: with every particle active, a slice of the list itself); geometry(batch) computes every slot's r_ij and its cut-off flags in_reach
/// (r < extent max(h_i, h_j)) and in_support (r < extent h_ij), for_each_pair's two tests; the
/// engine counts the slots in reach, keeps those in the support (in order, batch.keep), and
/// terms(batch) evaluates only those; then scatter(batch, receiver_i, receiver_j) adds them slot
/// after slot (receiver_x[s]: the slot's member's accumulator, or nullptr). The sums are formed in
/// list order, exactly as for_each_pair forms them.
/// Listed pairs per owned particle from which for_each_pair_batched cuts its batches at the ends
/// of the particles' runs (PairBatchSlots::one_first).
inline constexpr std::size_t kRunBatch = 64;

template <class Batch, class Acc, class GeometryFn, class TermsFn, class ScatterFn>
PairCounts for_each_pair_batched(const PairList& pairs, std::size_t n_owned, PairAccumulators<Acc>& acc,
                                 GeometryFn&& geometry, TermsFn&& terms, ScatterFn&& scatter, ActiveParticles active = {}) {
  const std::uint32_t* first = pairs.first.data();
  const std::uint32_t* second = pairs.second.data();
  ReceiverTable& receivers = thread_scratch<ReceiverTable>();
  receivers.build(pairs, n_owned, active);
  return for_each_thread_block(pairs, n_owned, acc, [&](Block block, const auto& route, PairCounts& seen) {
    Batch batch;  // ~25 kB with the receivers, on this thread's stack, reused for every batch of the block
    Acc* receiver_i[Batch::capacity];
    Acc* receiver_j[Batch::capacity];
    batch.count = 0;
    auto flush = [&] {
      geometry(batch);
      // Without branches on the cut-off, which is a coin toss for the predictor: every slot is
      // copied to the next free place, which advances only for a slot in the support (such a slot
      // is also in reach, h_ij <= max(h_i, h_j)). The counts and the table are read into locals
      // (the lookup is ReceiverTable's): the batch's stores could alias them for the compiler,
      // which would then keep them in memory, one load and store per slot.
      std::size_t kept = 0, in_reach_count = 0, links = 0;
      Acc* const own = route.own;
      bool reroute = false;
      if constexpr (std::decay_t<decltype(route)>::splits)
        reroute = route.may_leave(batch.listed_i, batch.listed_j, batch.count);
      const std::uint32_t* table = receivers.index.data();
      const std::size_t table_size = receivers.index.size();
      const std::size_t count = batch.count;
      for (std::size_t s = 0; s < count; ++s) {
        const std::uint32_t p = batch.listed_i[s], q = batch.listed_j[s];
        const std::uint32_t r_i = p < table_size ? table[p] : ReceiverTable::kNone;
        const std::uint32_t r_j = q < table_size ? table[q] : ReceiverTable::kNone;
        const std::size_t in_reach = batch.in_reach[s] != 0;
        in_reach_count += in_reach;
        links += in_reach * ((r_i != ReceiverTable::kNone) + (r_j != ReceiverTable::kNone));
        batch.keep(s, kept);
        receiver_i[kept] = r_i == ReceiverTable::kNone ? nullptr : own + r_i;
        receiver_j[kept] = r_j == ReceiverTable::kNone ? nullptr : own + r_j;
        kept += batch.in_support[s] != 0;
      }
      if constexpr (std::decay_t<decltype(route)>::splits) {
        if (reroute) {
          route.reroute(receiver_i, kept);
          route.reroute(receiver_j, kept);
        }
      }
      seen.pairs += in_reach_count;
      seen.owned_links += links;
      batch.count = kept;
      if (kept > 0) {
        terms(batch);
        scatter(batch, static_cast<Acc* const*>(receiver_i), static_cast<Acc* const*>(receiver_j));
      }
      batch.count = 0;
    };
    if (active.all()) {
      // Every listed pair: the batch is a plain slice of the list. Where a particle's run of pairs
      // is long (many neighbours: the list averages kRunBatch pairs or more per owned particle) the
      // slices end with the runs, so that all slots of a batch share their first member; the pairs
      // and their order are the same, so are the sums.
      const bool by_run = pairs.size() >= kRunBatch * n_owned;
      for (std::size_t k0 = block.begin; k0 < block.end;) {
        std::size_t end = std::min(k0 + Batch::capacity, block.end);
        if (by_run) {
          std::size_t run_end = k0 + 1;
          while (run_end < end && first[run_end] == first[k0]) ++run_end;
          end = run_end;
        }
        const std::size_t count = end - k0;
        batch.listed_i = first + k0;
        batch.listed_j = second + k0;
        for (std::size_t s = 0; s < count; ++s) batch.k[s] = k0 + s;
        batch.count = count;
        batch.one_first = by_run;
        flush();
        k0 = end;
      }
      batch.one_first = false;
      return;
    }
    batch.listed_i = batch.i;  // the engine gathers the slots with an active member
    batch.listed_j = batch.j;
    // Locals, not captures or members: the slots' stores would otherwise make the compiler reload
    // the list, the flags and the count at every pair of this scan over the whole list.
    const std::uint32_t* const first_of = first;
    const std::uint32_t* const second_of = second;
    const std::uint8_t* const flag = active.flag;
    const std::size_t end = block.end;
    std::size_t count = 0;
    for (std::size_t k = block.begin; k < end; ++k) {
      const std::uint32_t i = first_of[k], j = second_of[k];
      if ((flag[i] | flag[j]) == 0) continue;  // no member at a sync point
      batch.i[count] = i;
      batch.j[count] = j;
      batch.k[count] = k;
      if (++count == Batch::capacity) {
        batch.count = count;
        flush();
        count = 0;
      }
    }
    batch.count = count;
    if (count > 0) flush();
  });
}

}  // namespace deflect::solver
