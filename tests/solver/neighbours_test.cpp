#include "deflect/solver/neighbours.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <set>

using namespace deflect::solver;

namespace {
std::set<std::pair<std::uint32_t, std::uint32_t>> as_set(const PairList& pairs) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    out.insert({std::min(pairs.first[k], pairs.second[k]), std::max(pairs.first[k], pairs.second[k])});
  }
  return out;
}
}  // namespace

TEST_CASE("k-d tree pair search equals brute force for variable h, each pair once", "[neighbours]") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::size_t n = 1500, n_owned = 1200;
  std::vector<Vec3> x(n);
  std::vector<double> h(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = Vec3(unit(rng), unit(rng), unit(rng));
    h[i] = 0.02 + 0.06 * unit(rng) * unit(rng);  // a factor-4 spread of h
  }
  h[7] = h[8];  // an exact tie must still give one entry
  x[8] = x[7] + Vec3(0.01, 0.0, 0.0);
  PairList fast, slow;
  find_pairs(x, h, n_owned, 2.0, fast);
  find_pairs_brute_force(x, h, n_owned, 2.0, slow);
  const auto fast_set = as_set(fast);
  INFO("pairs: " << fast.size() << " (brute force " << slow.size() << ")");
  CHECK(fast.size() == fast_set.size());  // no duplicates
  CHECK(fast_set == as_set(slow));
  for (std::size_t k = 0; k < fast.size(); ++k) {
    const auto i = fast.first[k], j = fast.second[k];
    CHECK_FALSE((i >= n_owned && j >= n_owned));
    REQUIRE((x[i] - x[j]).norm() < 2.0 * std::max(h[i], h[j]));
  }
}
