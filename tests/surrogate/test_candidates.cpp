// Candidate generation: points the surrogate predicts inside the target window.
#include <catch2/catch.hpp>

#include <iostream>
#include <random>

#include "deflect/surrogate/candidates.hpp"

using namespace deflect::surrogate;

namespace {
double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// y = x0 + x1 on 400 random points of the unit square.
void training_set(Matrix& x, Eigen::VectorXd& y) {
  std::mt19937_64 rng(9);
  x.resize(400, 2);
  y.resize(400);
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    x(i, 0) = unit(rng);
    x(i, 1) = unit(rng);
    y[i] = x(i, 0) + x(i, 1);
  }
}
}  // namespace

TEST_CASE("kept candidates are predicted inside the window, and the count is reported", "[surrogate][candidates]") {
  Matrix x;
  Eigen::VectorXd y;
  training_set(x, y);
  const RegressionTree tree = RegressionTree::fit(x, y);
  std::mt19937_64 rng(1);
  const UnitPointSampler sampler = [&](std::span<double> p) {
    for (auto& c : p) c = unit(rng);
  };
  CandidateRequest request;
  request.window = {0.9, 1.1};  // a band of area ~0.2 around x0 + x1 = 1
  request.wanted = 500;
  const CandidateSet set = generate_candidates(tree, sampler, request);
  REQUIRE(set.complete());
  CHECK(set.found() == 500);
  CHECK(set.predictions.minCoeff() >= 0.9);
  CHECK(set.predictions.maxCoeff() <= 1.1);
  const double acceptance = 500.0 / static_cast<double>(set.drawn);
  double worst_truth_miss = 0.0;
  for (Eigen::Index i = 0; i < set.points.rows(); ++i) {
    const double truth = set.points(i, 0) + set.points(i, 1);
    worst_truth_miss = std::max(worst_truth_miss, std::max(0.9 - truth, truth - 1.1));
  }
  std::cout << "candidates: acceptance " << acceptance << " (band area 0.19), worst true miss " << worst_truth_miss << "\n";
  CHECK(acceptance == Approx(0.19).margin(0.05));
  CHECK(worst_truth_miss < 0.15);

  request.wanted = 100;
  request.max_draws = 200;
  request.window = {1.98, 2.5};  // almost empty corner
  const CandidateSet scarce = generate_candidates(tree, sampler, request);
  std::cout << "scarce window: found " << scarce.found() << " of " << scarce.wanted << " in " << scarce.drawn << " draws\n";
  CHECK_FALSE(scarce.complete());
  CHECK(scarce.drawn == 200);
}

TEST_CASE("a forest's spread widens what counts as a hit", "[surrogate][candidates]") {
  Matrix x;
  Eigen::VectorXd y;
  training_set(x, y);
  ForestParams params;
  params.tree_count = 30;
  const RandomForest forest = RandomForest::fit(x, y, params);
  const auto count_hits = [&](double multiplier) {
    std::mt19937_64 rng(2);
    CandidateRequest request;
    request.window = {0.95, 1.05};
    request.spread_multiplier = multiplier;
    request.wanted = 20'000;  // = max_draws: every draw is judged, none stops the loop early
    request.max_draws = 20'000;
    const CandidateSet set = generate_candidates(forest, [&](std::span<double> p) { for (auto& c : p) c = unit(rng); }, request);
    for (Eigen::Index i = 0; i < set.points.rows(); ++i) {
      const double m = set.predictions[i];
      const double gap = m < 0.95 ? 0.95 - m : (m > 1.05 ? m - 1.05 : 0.0);
      REQUIRE(gap <= multiplier * set.spreads[i] + 1e-15);
    }
    return set.found();
  };
  const std::size_t strict = count_hits(0.0), loose = count_hits(2.0);
  std::cout << "forest candidates from 20000 draws: mean in window " << strict << ", within 2 spreads " << loose << "\n";
  CHECK(loose > strict);
}

TEST_CASE("candidate generation rejects a bad request with a message", "[surrogate][errors]") {
  Matrix x;
  Eigen::VectorXd y;
  training_set(x, y);
  const RegressionTree tree = RegressionTree::fit(x, y, TreeParams{4, 2, 1, 0, 0});
  const UnitPointSampler sampler = [](std::span<double> p) { for (auto& c : p) c = 0.5; };
  CandidateRequest request;
  request.window = {1.0, 0.5};
  CHECK_THROWS_WITH(generate_candidates(tree, sampler, request), Catch::Contains("low < high"));
  request.window = {0.5, 1.0};
  request.wanted = 10;
  request.max_draws = 5;
  CHECK_THROWS_WITH(generate_candidates(tree, sampler, request), Catch::Contains("max_draws"));
}
