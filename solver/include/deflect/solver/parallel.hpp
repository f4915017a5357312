#pragma once
// Threads inside a rank (OpenMP). Work is split by a thread *index* t in [0, threads), not by
// whichever OS thread runs it, and every split is contiguous and a function of the problem size
// alone: a result depends on the thread count (the order of a reduction's partial sums) but
// never on scheduling, so a run is bit-reproducible at a fixed ranks x threads layout.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace deflect::solver {

/// Threads a parallel region uses: `--threads N`, else OMP_NUM_THREADS, else 1 (set_threads()).
int max_threads();
/// Sets the thread count of every later parallel region (>= 1).
void set_threads(int threads);

/// This thread's persistent scratch object of type T, kept between calls so that a sweep does not
/// allocate per step. One object per type and thread: a caller must not hold it across a call to
/// another user of the same type. Bind it to a reference before a parallel region: the worker
/// threads' lambdas then see the caller's object (a thread_local named inside a lambda would be
/// the worker's own).
template <class T>
T& thread_scratch() {
  static thread_local T value;
  return value;
}

/// Calls fn(t) once for every t in [0, threads), in parallel; a team smaller than asked for
/// still runs every t.
template <class Fn>
void parallel_region(int threads, Fn&& fn) {
  if (threads <= 1) {
    fn(0);
    return;
  }
#ifdef _OPENMP
#pragma omp parallel num_threads(threads)
  {
    for (int t = omp_get_thread_num(); t < threads; t += omp_get_num_threads()) fn(t);
  }
#else
  for (int t = 0; t < threads; ++t) fn(t);
#endif
}

/// The contiguous block [begin, end) of `count` items that thread t of `threads` takes.
struct Block {
  std::size_t begin, end;
};
inline Block block_of(std::size_t count, int t, int threads) {
  return {count * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads),
          count * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads)};
}

/// Threads worth starting for `count` items of which `grain` are worth one thread.
inline int threads_for(std::size_t count, std::size_t grain) {
  return std::max(1, std::min(max_threads(), static_cast<int>(count / grain + 1)));
}

/// fn(i) for every i in [0, count), threads over contiguous blocks. For element-wise passes,
/// whose results do not depend on the split.
template <class Fn>
void parallel_for(std::size_t count, Fn&& fn, std::size_t grain = 2048) {
  const int threads = threads_for(count, grain);
  parallel_region(threads, [&](int t) {
    const Block b = block_of(count, t, threads);
    for (std::size_t i = b.begin; i < b.end; ++i) fn(i);
  });
}

/// fn(i) for every index i of `members` (a material group), threads over contiguous blocks.
template <class Fn>
void parallel_for_each(std::span<const std::uint32_t> members, Fn&& fn, std::size_t grain = 2048) {
  parallel_for(members.size(), [&](std::size_t k) { fn(members[k]); }, grain);
}

/// fn(block) for contiguous sub-spans of `members` that cover it: for the span-taking material
/// models (EOS, strength), which are const and keep no state between calls.
template <class Fn>
void parallel_blocks(std::span<const std::uint32_t> members, Fn&& fn, std::size_t grain = 2048) {
  const int threads = threads_for(members.size(), grain);
  parallel_region(threads, [&](int t) {
    const Block b = block_of(members.size(), t, threads);
    if (b.end > b.begin) fn(members.subspan(b.begin, b.end - b.begin));
  });
}

/// fold(i, partial) for every i in [0, count), each thread over its contiguous block into its own
/// copy of `identity`; then merge(total, partial) over the threads' partials in thread order,
/// starting from `identity`. Deterministic at a fixed thread count, and the same for any split
/// where merge is exact (min, max, integer counts).
template <class T, class Fold, class Merge>
T parallel_reduce(std::size_t count, const T& identity, Fold&& fold, Merge&& merge, std::size_t grain = 4096) {
  const int threads = threads_for(count, grain);
  std::vector<T> partial(static_cast<std::size_t>(threads), identity);
  parallel_region(threads, [&](int t) {
    T mine = identity;  // a local, not partial[t]: the threads' partials share cache lines
    const Block b = block_of(count, t, threads);
    for (std::size_t i = b.begin; i < b.end; ++i) fold(i, mine);
    partial[static_cast<std::size_t>(t)] = std::move(mine);
  });
  T total = identity;
  for (const T& p : partial) merge(total, p);
  return total;
}

/// min over i in [0, count) of value(i), or `none` for count = 0. Exact for any split (min is
/// associative without round-off).
template <class Fn>
double parallel_min(std::size_t count, Fn&& value, double none, std::size_t grain = 4096) {
  return parallel_reduce(
      count, none, [&](std::size_t i, double& m) { m = std::min(m, value(i)); },
      [](double& m, double p) { m = std::min(m, p); }, grain);
}

/// The number of i in [0, count) for which fn(i) (which may also do element-wise work) is true.
/// Exact for any split.
template <class Fn>
std::size_t parallel_count(std::size_t count, Fn&& fn, std::size_t grain = 4096) {
  return parallel_reduce(
      count, std::size_t{0}, [&](std::size_t i, std::size_t& c) { c += fn(i) ? 1 : 0; },
      [](std::size_t& c, std::size_t p) { c += p; }, grain);
}

/// The smallest i in [0, count) with bad(i), or count when there is none: the same answer as a
/// sequential scan, for any split.
template <class Fn>
std::size_t parallel_find_first(std::size_t count, Fn&& bad, std::size_t grain = 4096) {
  const int threads = threads_for(count, grain);
  std::vector<std::size_t> partial(static_cast<std::size_t>(threads), count);
  parallel_region(threads, [&](int t) {
    const Block b = block_of(count, t, threads);
    for (std::size_t i = b.begin; i < b.end; ++i) {
      if (bad(i)) {
        partial[static_cast<std::size_t>(t)] = i;
        break;
      }
    }
  });
  return *std::min_element(partial.begin(), partial.end());
}

}  // namespace deflect::solver
