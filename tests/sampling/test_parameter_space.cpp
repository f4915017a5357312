// Parameter spaces: axes, unit-cube mapping, constraints, JSON, and their error messages.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>

#include "deflect/sampling/parameter_space.hpp"
#include "deflect/sampling/random.hpp"

using namespace deflect::sampling;

namespace {
// Phase "weak fractured rock" of configs/paper/search_spaces.json.
ParameterSpace weak_rock() {
  ParameterSpace space;
  space.add_axis({"Y_s0_Pa", 1e3, 1e6, Scale::log, "Pa"})
      .add_axis({"Y_d0_Pa", 1e1, 1e5, Scale::log, "Pa"})
      .add_axis({"G_s0_Pa", 1e7, 1e10, Scale::log, "Pa"})
      .add_axis({"G_d0_Pa", 1e5, 1e9, Scale::log, "Pa"})
      .add_axis({"neg_P_min_Pa", 1e1, 1e8, Scale::log, "Pa"})
      .add_axis({"neg_Pd_min_Pa", 1e-1, 1e5, Scale::log, "Pa"})
      .add_axis({"porosity", 0.05, 0.70, Scale::linear, ""});
  space.add_constraint("Y_d0_Pa < Y_s0_Pa").add_constraint("G_d0_Pa < G_s0_Pa")
      .add_constraint("abs(neg_Pd_min_Pa) < abs(neg_P_min_Pa)");
  return space;
}
}  // namespace

TEST_CASE("unit-cube mapping is linear or log10 and inverts", "[sampling]") {
  const ParameterSpace space = weak_rock();
  CHECK(space.to_physical(0, 0.0) == Approx(1e3));
  CHECK(space.to_physical(0, 0.5) == Approx(std::sqrt(1e3 * 1e6)));  // geometric midpoint on a log axis
  CHECK(space.to_physical(6, 0.5) == Approx(0.375));
  Rng rng(1);
  double worst = 0.0;
  for (int i = 0; i < 1000; ++i) {
    double u[7];
    for (double& c : u) c = unit_uniform(rng);
    const Eigen::VectorXd physical = space.to_physical(u);
    const Eigen::VectorXd back = space.to_unit(std::span<const double>(physical.data(), 7));
    for (int k = 0; k < 7; ++k) worst = std::max(worst, std::abs(back[k] - u[k]));
  }
  std::cout << "unit -> physical -> unit: max round-trip error " << worst << "\n";
  CHECK(worst < 1e-12);
}

TEST_CASE("constraints compare physical values, abs() included", "[sampling]") {
  const ParameterSpace space = weak_rock();
  Eigen::VectorXd p(7);
  p << 1e4, 1e3, 1e8, 1e6, 1e5, 1e2, 0.3;
  CHECK(space.first_violation(std::span<const double>(p.data(), 7)).empty());
  p[1] = 2e4;  // Y_d0 > Y_s0
  CHECK(space.first_violation(std::span<const double>(p.data(), 7)) == "Y_d0_Pa < Y_s0_Pa");
  const Eigen::VectorXd u = space.to_unit(std::span<const double>(p.data(), 7));
  CHECK_FALSE(space.satisfies_unit(std::span<const double>(u.data(), 7)));
}

TEST_CASE("bad axes and constraints are rejected with the axis named", "[sampling][errors]") {
  ParameterSpace space;
  CHECK_THROWS_WITH(space.add_axis({"Y_s0_Pa", 1e6, 1e3, Scale::log, "Pa"}), Catch::Contains("'Y_s0_Pa'") && Catch::Contains("less than max"));
  CHECK_THROWS_WITH(space.add_axis({"G_s0_Pa", 0.0, 1e3, Scale::log, "Pa"}), Catch::Contains("'G_s0_Pa'") && Catch::Contains("positive"));
  CHECK_THROWS_WITH(space.add_axis({"porosity", 0.5, 0.5, Scale::linear, ""}), Catch::Contains("'porosity'"));
  space.add_axis({"a", 0, 1, Scale::linear, ""}).add_axis({"b", 2, 3, Scale::linear, ""});
  CHECK_THROWS_WITH(space.add_axis({"a", 0, 1, Scale::linear, ""}), Catch::Contains("'a' is defined twice"));
  CHECK_THROWS_WITH(space.add_constraint("a < Y_s0_Pa"), Catch::Contains("unknown axis 'Y_s0_Pa'"));
  CHECK_THROWS_WITH(space.add_constraint("b < a"), Catch::Contains("leaves no volume"));
  CHECK_THROWS_WITH(space.add_constraint("a ~ b"), Catch::Contains("expected"));
  CHECK_THROWS_WITH(space.axis_index("c"), Catch::Contains("no axis 'c'"));
  CHECK_THROWS_WITH(space.to_unit(std::vector<double>{0.5}), Catch::Contains("1 coordinates"));
}

TEST_CASE("spaces load from and save to the campaign JSON form", "[sampling][json]") {
  const auto json = nlohmann::json::parse(R"({
    "axes": [{"name": "Y_s0_Pa", "min": 1e3, "max": 1e6, "scale": "log", "unit": "Pa"},
             {"name": "Y_d0_Pa", "min": 10, "max": 1e5, "scale": "log", "unit": "Pa"},
             {"name": "porosity", "min": 0.05, "max": 0.7}],
    "constraints": ["Y_d0_Pa < Y_s0_Pa"]})");
  const ParameterSpace space = space_from_json(json);
  CHECK(space.dimension() == 3);
  CHECK(space.axes()[2].scale == Scale::linear);
  CHECK(space.constraints().size() == 1);
  const ParameterSpace again = space_from_json(space_to_json(space));
  CHECK(space_to_json(again) == space_to_json(space));

  auto bad = json;
  bad["axes"][1]["scale"] = "ln";
  CHECK_THROWS_WITH(space_from_json(bad), Catch::Contains("/axes/1/scale") && Catch::Contains("Y_d0_Pa"));
  bad = json;
  bad["axes"][0]["maximum"] = 3;
  CHECK_THROWS_WITH(space_from_json(bad), Catch::Contains("unknown key '/axes/0/maximum'"));
  bad = json;
  bad["axes"][2].erase("min");
  CHECK_THROWS_WITH(space_from_json(bad), Catch::Contains("/axes/2/min"));
  bad = json;
  bad["constraints"][0] = "Y_d0_Pa < Y_x";
  CHECK_THROWS_WITH(space_from_json(bad), Catch::Contains("unknown axis 'Y_x'"));
}

TEST_CASE("scan seeds are deterministic and distinct", "[sampling]") {
  CHECK(scan_seed(42, 3) == scan_seed(42, 3));
  CHECK(scan_seed(42, 3) != scan_seed(42, 4));
  CHECK(scan_seed(42, 3) != scan_seed(43, 3));
  Rng rng(scan_seed(1, 0));
  double sum = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) sum += unit_uniform(rng);
  std::cout << "mean of " << n << " unit draws: " << sum / n << "\n";
  CHECK(std::abs(sum / n - 0.5) < 5.0 * std::sqrt(1.0 / 12.0 / n));
}
