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

/// Adds slots [0, count) into their members' sums in slot order: add(sums, s, first_member) adds
/// slot s's side for its first (or second) member to `sums`, a Held (default-constructible, with
/// load(const Acc&) and store(Acc&)); receiver_i[s] / receiver_j[s] is the member's Acc, or nullptr.
/// The list is ordered by first member, so the current run's first member's sums stay in one Held
/// (registers) while its slots last, instead of a load-add-store through memory per slot whose
/// store-to-load latency chains the slots. A second member that receives into the run's sums (a
/// periodic self-image of that particle) adds to the Held too: every add lands where the memory
/// form would put it, in the same order, so the sums are bit-identical. Pays where runs are long
/// (the gas sweeps: ~130 pairs in the support per particle on the shock tube); the solid sweep's
/// runs of ~13 were slower this way (bench/README.md).
template <class Held, class Acc, class Add>
[[gnu::always_inline]] inline void scatter_in_runs(std::size_t count, Acc* const* receiver_i, Acc* const* receiver_j,
                                                   Add&& add) {
  Acc* run = nullptr;
  Held held{};
  for (std::size_t s = 0; s < count; ++s) {
    Acc* const acc_i = receiver_i[s];
    if (acc_i != run) {
      if (run != nullptr) held.store(*run);
      run = acc_i;
      if (run != nullptr) held.load(*run);
    }
    if (run != nullptr) add(held, s, true);
    if (Acc* const acc_j = receiver_j[s]) {
      if (acc_j == run) {
        add(held, s, false);
      } else {
        Held other{};
        other.load(*acc_j);
        add(other, s, false);
        other.store(*acc_j);
      }
    }
  }
  if (run != nullptr) held.store(*run);
}

}  // namespace deflect::solver::pair
