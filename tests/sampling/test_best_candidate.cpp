// Best-candidate selection against a brute-force greedy reference and against random picks.
#include <catch2/catch.hpp>

#include <iostream>
#include <limits>

#include "deflect/sampling/best_candidate.hpp"
#include "deflect/sampling/designs.hpp"

using namespace deflect::sampling;

namespace {
ParameterSpace cube(std::size_t d) {
  ParameterSpace space;
  for (std::size_t i = 0; i < d; ++i) {
    std::string name = "x";  // (not "x" + to_string: GCC 12 -Wrestrict false positive, PR 105329)
    name += std::to_string(i);
    space.add_axis({name, 0.0, 1.0, Scale::linear, ""});
  }
  return space;
}

// The definition, evaluated literally: every round recomputes every distance.
std::vector<std::size_t> brute_force_greedy(const PointSet& candidates, const PointSet& existing, std::size_t k) {
  std::vector<std::size_t> picked;
  const auto distance_sq = [&](const PointSet& a, Eigen::Index i, const PointSet& b, Eigen::Index j) {
    double s = 0.0;
    for (Eigen::Index c = 0; c < a.cols(); ++c) s += (a(i, c) - b(j, c)) * (a(i, c) - b(j, c));
    return s;
  };
  while (picked.size() < k) {
    std::size_t best = 0;
    double best_distance = -1.0;
    for (Eigen::Index i = 0; i < candidates.rows(); ++i) {
      if (std::find(picked.begin(), picked.end(), static_cast<std::size_t>(i)) != picked.end()) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < existing.rows(); ++j) nearest = std::min(nearest, distance_sq(candidates, i, existing, j));
      for (const std::size_t p : picked) nearest = std::min(nearest, distance_sq(candidates, i, candidates, static_cast<Eigen::Index>(p)));
      if (nearest > best_distance) {
        best_distance = nearest;
        best = static_cast<std::size_t>(i);
      }
    }
    picked.push_back(best);
  }
  return picked;
}
}  // namespace

TEST_CASE("best-candidate selection equals the brute-force greedy reference", "[sampling][reference]") {
  for (const std::size_t existing_count : {0, 1, 40, 300}) {
    const ParameterSpace space = cube(7);
    Rng rng(scan_seed(2022, static_cast<int>(existing_count)));
    const PointSet existing = random_design(space, existing_count, rng);
    const PointSet candidates = random_design(space, 2000, rng);
    const Selection fast = select_best_candidates(candidates, existing, 16);
    const std::vector<std::size_t> reference = brute_force_greedy(candidates, existing, 16);
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < 16; ++i) mismatches += fast.indices[i] != reference[i];
    std::cout << "best-candidate vs brute force (" << existing_count << " existing): " << mismatches
              << " of 16 picks differ; first pick's nearest distance " << fast.nearest_distance.front() << "\n";
    INFO("existing " << existing_count);
    CHECK(fast.indices == reference);
    // Greedy farthest-first: each pick's gap is no larger than the previous one's.
    CHECK(std::is_sorted(fast.nearest_distance.rbegin(), fast.nearest_distance.rend()));
  }
}

TEST_CASE("selected points are farther apart than randomly chosen ones", "[sampling]") {
  const ParameterSpace space = cube(7);
  Rng rng(5);
  const PointSet existing = random_design(space, 40, rng);
  const PointSet candidates = random_design(space, 10000, rng);
  const Selection selection = select_best_candidates(candidates, existing, 16);
  // Gap of a set of picks: the smallest distance from a pick to any other run or pick.
  const auto gap = [&](const std::vector<std::size_t>& picks) {
    double smallest = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < picks.size(); ++a) {
      const auto row = candidates.row(static_cast<Eigen::Index>(picks[a]));
      for (Eigen::Index j = 0; j < existing.rows(); ++j) smallest = std::min(smallest, (row - existing.row(j)).norm());
      for (std::size_t b = a + 1; b < picks.size(); ++b)
        smallest = std::min(smallest, (row - candidates.row(static_cast<Eigen::Index>(picks[b]))).norm());
    }
    return smallest;
  };
  const double selected_gap = gap(selection.indices);
  const double selected_pairwise = min_pairwise_distance(take_rows(candidates, selection.indices));
  double random_best_gap = 0.0, random_mean_gap = 0.0, random_best_pairwise = 0.0;
  const int trials = 50;
  for (int t = 0; t < trials; ++t) {
    std::vector<std::size_t> pick;
    for (int i = 0; i < 16; ++i) pick.push_back(uniform_index(rng, 10000));
    const double g = gap(pick);
    random_best_gap = std::max(random_best_gap, g);
    random_mean_gap += g / trials;
    random_best_pairwise = std::max(random_best_pairwise, min_pairwise_distance(take_rows(candidates, pick)));
  }
  std::cout << "16 picks from 10000 beside 40 runs: min distance to runs/picks, best-candidate " << selected_gap
            << " vs random mean " << random_mean_gap << ", best of " << trials << " " << random_best_gap
            << "; min pairwise among picks " << selected_pairwise << " vs best random " << random_best_pairwise << "\n";
  CHECK(selected_gap > random_best_gap);
  CHECK(selected_pairwise > random_best_pairwise);
}

TEST_CASE("best-candidate selection rejects bad requests", "[sampling][errors]") {
  PointSet candidates(3, 2), existing(1, 3);
  candidates.setConstant(0.5);
  existing.setConstant(0.1);
  CHECK_THROWS_WITH(select_best_candidates(candidates, PointSet(), 4), Catch::Contains("asked for 4 points from a pool of 3"));
  CHECK_THROWS_WITH(select_best_candidates(candidates, existing, 1), Catch::Contains("coordinates"));
  candidates(1, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(select_best_candidates(candidates, PointSet(), 1), Catch::Contains("non-finite"));
}
