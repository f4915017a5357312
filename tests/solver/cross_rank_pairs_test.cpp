// Pairs across ranks evaluated once (PairList::ghost_slots, numerics.newton_across_ranks): the
// rule that names the evaluating rank, and the pair search that applies it. The sums' trip home
// (Domain::return_ghost_sums) is checked end to end by the 1-against-2-rank tests (tests/mpi).
#include "deflect/solver/neighbours.hpp"

#include <catch2/catch.hpp>

#include <cstdint>
#include <iostream>
#include <set>
#include <utility>
#include <vector>

using namespace deflect::solver;

TEST_CASE("cross-rank pairs: exactly one of the two ranks evaluates each pair", "[neighbours][ranks]") {
  std::size_t disagreements = 0, pairs = 0;
  for (std::int64_t a = 0; a < 300; ++a) {
    for (std::int64_t b = 0; b < 300; ++b) {
      if (a == b) continue;
      ++pairs;
      disagreements += evaluates_here(a, b) == evaluates_here(b, a);
    }
  }
  std::cout << "cross-rank rule: " << disagreements << " of " << pairs << " id pairs evaluated on both or neither rank\n";
  CHECK(disagreements == 0);
}

TEST_CASE("cross-rank pairs: the search lists a cross pair on the rank the rule names, and every other pair as before",
          "[neighbours][ranks]") {
  // A 16^3 lattice numbered x fastest, cut at z = 8: the "rank" below owns z < 8 and holds the
  // layers above within reach as ghosts (ids of the other rank). Along this cut every id below is
  // smaller than every id above, so a smaller-id rule would give this rank all cross pairs, and
  // vertical neighbours differ by 256 (same parity), so a parity rule would give it 56 %.
  const int n = 16;
  const double dx = 1.0, h = 1.3 * dx, extent = 2.0;
  std::vector<Vec3> x;
  std::vector<double> hs;
  std::vector<std::int64_t> ids;
  auto add = [&](int i, int j, int k) {
    x.emplace_back(i * dx, j * dx, k * dx);
    hs.push_back(h);
    ids.push_back(i + n * (j + n * k));
  };
  for (int k = 0; k < n / 2; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) add(i, j, k);
  const std::size_t n_owned = x.size();
  for (int k = n / 2; k < n / 2 + 3; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) add(i, j, k);

  CellPairSearch search;
  PairList all, once;
  search.find(x, hs, n_owned, extent, all, {});
  search.find(x, hs, n_owned, extent, once, {}, ids);

  std::set<std::pair<std::uint32_t, std::uint32_t>> expected, listed;
  std::size_t cross = 0, cross_here = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const std::uint32_t i = all.first[k], j = all.second[k];
    const bool is_cross = j >= n_owned;
    cross += is_cross;
    if (is_cross && !evaluates_here(ids[i], ids[j])) continue;
    cross_here += is_cross;
    expected.insert({i, j});
  }
  for (std::size_t k = 0; k < once.size(); ++k) listed.insert({once.first[k], once.second[k]});
  const double share = static_cast<double>(cross_here) / static_cast<double>(cross);
  std::cout << "cross-rank search: " << all.size() << " pairs, " << cross << " across the cut, " << cross_here
            << " of them listed here (share " << share << "); " << once.size() << " listed with the rule\n";
  CHECK(cross > 1000);
  CHECK(once.size() == expected.size());
  CHECK(listed == expected);
  CHECK(once.ghost_slots == 0);  // the caller's to set
  // Either side of a cut between blocks of consecutive ids takes about half of the pairs.
  CHECK(share > 0.47);
  CHECK(share < 0.53);
}
