// The pair engine's threads: each thread sums its own range of particles in place and the others'
// into a foreign buffer that is merged afterwards (PairAccumulators). Every pair adds small
// integers, so each particle's sums are exact whatever their association, and 1, 2 and 3 threads
// must give the serial reference bit for bit: on the list in search order, on a shuffled list
// (ranges that say nothing about the receivers: most sums foreign), with ghosts, with an active
// subset, and on repeated sweeps (a foreign place not cleared would be counted twice).
#include "deflect/solver/neighbours.hpp"
#include "deflect/solver/pair_loop.hpp"
#include "deflect/solver/parallel.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <iostream>
#include <numeric>
#include <random>
#include <vector>

using namespace deflect::solver;

namespace {

// Pad widens the sums past kSplitSums' threshold: 0 takes the whole-buffer scheme, 20 the split
// (its buffer of every owned particle, 184 bytes each, is larger than kWholeBufferBytes).
template <int Pad>
struct IntegerSums {
  double from_first = 0.0, from_second = 0.0, pairs = 0.0;
  double pad[Pad > 0 ? Pad : 1] = {};
  void merge(const IntegerSums& o) {
    from_first += o.from_first;
    from_second += o.from_second;
    pairs += o.pairs;
  }
};

constexpr double kExtent = 2.0;

double first_term(std::uint32_t i, std::uint32_t j) { return static_cast<double>((7 * i + j) % 97); }
double second_term(std::uint32_t i, std::uint32_t j) { return static_cast<double>((3 * j + i) % 89); }

struct Lattice {
  std::vector<Vec3> x;
  std::vector<double> h;
  std::size_t n_owned = 0;
};

// A jittered 22^3 lattice; the last 1,000 particles are ghosts.
Lattice lattice() {
  const int n = 22;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  Lattice l;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        l.x.push_back(Vec3(i + 0.3 * unit(rng), j + 0.3 * unit(rng), k + 0.3 * unit(rng)));
        l.h.push_back(1.2 * (1.0 + 0.2 * unit(rng)));
      }
  l.n_owned = l.x.size() - 1000;
  return l;
}

// The serial reference: what for_each_pair<Cutoff::either> must sum.
template <class Sums>
std::vector<Sums> reference(const Lattice& l, const PairList& pairs, ActiveParticles active) {
  std::vector<Sums> sums(l.n_owned);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const std::uint32_t i = pairs.first[k], j = pairs.second[k];
    if (!(active(i) || active(j))) continue;
    const double reach = kExtent * std::max(l.h[i], l.h[j]);
    if ((l.x[i] - l.x[j]).squaredNorm() >= reach * reach) continue;
    if (i < l.n_owned && active(i)) {
      sums[i].from_first += first_term(i, j);
      sums[i].pairs += 1.0;
    }
    if (j < l.n_owned && active(j)) {
      sums[j].from_second += second_term(i, j);
      sums[j].pairs += 1.0;
    }
  }
  return sums;
}

// Sums over `pairs` with `threads` threads (twice, into the same accumulators); the number of
// particles whose sums differ from the reference.
template <class Sums>
std::size_t mismatches(const Lattice& l, const PairList& pairs, ActiveParticles active, int threads,
                       PairAccumulators<Sums>& acc) {
  set_threads(threads);
  const auto expected = reference<Sums>(l, pairs, active);
  std::size_t wrong = 0;
  for (int repeat = 0; repeat < 2; ++repeat) {
    for_each_pair<Cutoff::either>(
        pairs, l.x, l.h, l.n_owned, kExtent, acc,
        [&](const PairGeometry& g, Sums* a_i, Sums* a_j) {
          if (a_i != nullptr) {
            a_i->from_first += first_term(g.i, g.j);
            a_i->pairs += 1.0;
          }
          if (a_j != nullptr) {
            a_j->from_second += second_term(g.i, g.j);
            a_j->pairs += 1.0;
          }
        },
        active);
    for (std::size_t i = 0; i < l.n_owned; ++i) {
      if (!active(i)) continue;
      const Sums& s = acc[i];
      wrong += s.from_first != expected[i].from_first || s.from_second != expected[i].from_second ||
               s.pairs != expected[i].pairs;
    }
  }
  set_threads(1);
  return wrong;
}

}  // namespace

TEST_CASE("pair engine threads: whole buffers or own ranges with foreign sums merged, exact for 1 to 3 threads",
          "[pairs]") {
  const Lattice l = lattice();
  PairList sorted;
  find_pairs(l.x, l.h, l.n_owned, kExtent, sorted);
  REQUIRE(sorted.size() > 3 * 8192);  // so that 3 threads each take a block

  PairList shuffled = sorted;
  std::vector<std::size_t> order(sorted.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(5));
  for (std::size_t k = 0; k < order.size(); ++k) {
    shuffled.first[k] = sorted.first[order[k]];
    shuffled.second[k] = sorted.second[order[k]];
  }

  std::vector<std::uint8_t> flags(l.x.size(), 0);
  for (std::size_t i = 0; i < flags.size(); i += 3) flags[i] = 1;
  const ActiveParticles every{};
  const ActiveParticles some{flags.data()};

  static_assert(!kSplitSums<IntegerSums<0>> && kSplitSums<IntegerSums<20>>);
  REQUIRE(l.n_owned * sizeof(IntegerSums<20>) > kWholeBufferBytes);  // or the engine takes whole buffers
  auto check = [&](auto& acc, const char* scheme) {  // one object through every case, as a sweep's scratch is
    for (int threads = 1; threads <= 3; ++threads) {
      const std::size_t in_order = mismatches(l, sorted, every, threads, acc);
      const std::size_t shuffled_wrong = mismatches(l, shuffled, every, threads, acc);
      const std::size_t active_wrong = mismatches(l, sorted, some, threads, acc);
      const std::size_t shuffled_active_wrong = mismatches(l, shuffled, some, threads, acc);
      std::cout << "pair engine, " << scheme << ", " << threads << " thread(s), " << sorted.size()
                << " listed pairs: particles off the exact sums: in order " << in_order << ", shuffled "
                << shuffled_wrong << ", active third " << active_wrong << ", both " << shuffled_active_wrong << "\n";
      CHECK(in_order == 0);
      CHECK(shuffled_wrong == 0);
      CHECK(active_wrong == 0);
      CHECK(shuffled_active_wrong == 0);
    }
  };
  PairAccumulators<IntegerSums<0>> whole;
  check(whole, "whole buffers");
  PairAccumulators<IntegerSums<20>> split;
  check(split, "owned ranges");
}
