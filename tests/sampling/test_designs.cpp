// Random, Latin-hypercube and Mitchell designs under constraints.
#include <catch2/catch.hpp>

#include <iostream>

#include "deflect/sampling/best_candidate.hpp"
#include "deflect/sampling/designs.hpp"

using namespace deflect::sampling;

namespace {
ParameterSpace constrained_square() {
  ParameterSpace space;
  space.add_axis({"Y_s0_Pa", 1e3, 1e6, Scale::log, "Pa"}).add_axis({"Y_d0_Pa", 1e1, 1e5, Scale::log, "Pa"});
  space.add_axis({"porosity", 0.05, 0.7, Scale::linear, ""});
  space.add_constraint("Y_d0_Pa < Y_s0_Pa");
  return space;
}
bool all_valid(const ParameterSpace& space, const PointSet& points) {
  for (Eigen::Index r = 0; r < points.rows(); ++r)
    if (!space.satisfies_unit(std::span<const double>(points.row(r).data(), space.dimension()))) return false;
  return (points.array() >= 0.0).all() && (points.array() < 1.0).all();
}
}  // namespace

TEST_CASE("random design honours constraints and is reproducible", "[sampling]") {
  const ParameterSpace space = constrained_square();
  Rng a(7), b(7);
  const PointSet first = random_design(space, 200, a);
  CHECK(all_valid(space, first));
  CHECK((first - random_design(space, 200, b)).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("Latin hypercube keeps one point per stratum under constraints", "[sampling]") {
  const ParameterSpace space = constrained_square();
  Rng rng(3);
  const std::size_t n = 64;
  const PointSet points = latin_hypercube(space, n, rng);
  CHECK(all_valid(space, points));
  for (Eigen::Index axis = 0; axis < points.cols(); ++axis) {
    std::vector<int> count(n, 0);
    for (Eigen::Index r = 0; r < points.rows(); ++r) ++count[static_cast<std::size_t>(points(r, axis) * n)];
    INFO("axis " << axis);
    CHECK(std::all_of(count.begin(), count.end(), [](int c) { return c == 1; }));
  }
}

TEST_CASE("a constraint with (almost) no volume is reported, not looped on", "[sampling][errors]") {
  ParameterSpace sliver;
  sliver.add_axis({"a", 0.0, 1.0, Scale::linear, ""}).add_axis({"b", 0.9999999999, 2.0, Scale::linear, ""});
  sliver.add_constraint("b < a");  // volume ~ 1e-10 of the box
  Rng rng(1);
  CHECK_THROWS_WITH(random_design(sliver, 1, rng), Catch::Contains("no volume") && Catch::Contains("'b < a'"));
}

TEST_CASE("Mitchell's generator spreads points better than random", "[sampling]") {
  const ParameterSpace space = constrained_square();
  Rng rng(11);
  const PointSet mitchell = mitchell_design(space, 40, rng, 10);
  double random_mean = 0.0;
  const int repeats = 20;
  for (int i = 0; i < repeats; ++i) random_mean += min_pairwise_distance(random_design(space, 40, rng)) / repeats;
  const double mitchell_min = min_pairwise_distance(mitchell);
  std::cout << "40 points, min pairwise distance: Mitchell " << mitchell_min << ", random (mean of " << repeats << ") "
            << random_mean << "\n";
  CHECK(all_valid(space, mitchell));
  CHECK(mitchell_min > 2.0 * random_mean);

  Rng again(11);
  CHECK((mitchell - mitchell_design(space, 40, again, 10)).cwiseAbs().maxCoeff() == 0.0);
}
