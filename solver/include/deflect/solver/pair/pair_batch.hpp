#pragma once
// The slots every pair batch has (solid_pair_batch.hpp, gas_pair_batch.hpp): what the batched
// engine (pair_loop.hpp for_each_pair_batched) fills and keeps. Each batch adds the arrays of its
// own geometry and terms.
#include <cstddef>
#include <cstdint>

namespace deflect::solver::pair {

struct PairBatchSlots {
  static constexpr std::size_t capacity = 128;
  std::size_t count = 0;
  // The slots' members as listed (the engine points these at a slice of the pair list, or at i
  // and j), and after keep() the members of the slots kept.
  const std::uint32_t* listed_i = i;
  const std::uint32_t* listed_j = j;
  std::uint32_t i[capacity], j[capacity];
  std::size_t k[capacity];  // the pair's place in the list
  // Cut-off of the slot: r < extent max(h_i, h_j) (the pair counts), r < extent h_ij (it interacts).
  std::int64_t in_reach[capacity], in_support[capacity];

  /// Moves slot `from`'s members and list place to slot `to` (to <= from).
  void keep_slot(std::size_t from, std::size_t to) { i[to] = listed_i[from], j[to] = listed_j[from], k[to] = k[from]; }
};

}  // namespace deflect::solver::pair
