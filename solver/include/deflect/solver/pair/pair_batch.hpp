#pragma once
// The slots every pair batch has (solid_pair_batch.hpp, gas_pair_batch.hpp): what the batched
// engine (pair_loop.hpp for_each_pair_batched) fills and keeps. Each batch adds the arrays of its
// own geometry and terms.
#include <cstddef>
#include <cstdint>

namespace deflect::solver::pair {

// Every slot array starts on a cache line (the struct is 64-byte aligned and each array's size a
// multiple of 64 bytes), so that the lanes' vector loads and stores never straddle two lines. A
// batch lives on a thread's stack, whose alignment otherwise moves with the code around it (the
// same kernels' time moved by a few percent from one build to the next). Measured together with
// the padding below: impact3d 1.2 % faster on one core.
struct alignas(64) PairBatchSlots {
  static constexpr std::size_t capacity = 128;
  // Each array holds a cache line more than the capacity, so that consecutive arrays are not a
  // multiple of 1 kB apart: a lane's load from one array and the store to another at the same slot
  // would otherwise be 4 kB apart, which a processor may take for a dependence (4K aliasing; the
  // reason, not measured apart from the alignment above).
  static constexpr std::size_t slots = capacity + 8;
  std::size_t count = 0;
  // Every slot has the same first member (the engine cuts batches at the ends of the list's runs
  // when they are long): the lanes then read that member's side once instead of gathering it.
  bool one_first = false;
  // The slots' members as listed (the engine points these at a slice of the pair list, or at i
  // and j), and after keep() the members of the slots kept.
  const std::uint32_t* listed_i = i;
  const std::uint32_t* listed_j = j;
  alignas(64) std::uint32_t i[slots];
  std::uint32_t j[slots];
  std::size_t k[slots];  // the pair's place in the list
  // Cut-off of the slot: r < extent max(h_i, h_j) (the pair counts), r < extent h_ij (it interacts).
  std::int64_t in_reach[slots], in_support[slots];

  /// Moves slot `from`'s members and list place to slot `to` (to <= from).
  void keep_slot(std::size_t from, std::size_t to) { i[to] = listed_i[from], j[to] = listed_j[from], k[to] = k[from]; }
};

}  // namespace deflect::solver::pair
