// Edge steps (docs/campaign.md "Edge brackets"): line probes from the outermost success of each
// axis side bracket the edge of the level set between a success and a miss, checked against the
// exact edge of the campaign tests' linear model along each probe line.
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/config.hpp"
#include "deflect/campaign/plan.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <map>

using namespace deflect::campaign;

namespace {

CampaignConfig edge_step_config() {
  auto config = campaign_config_from_json(deflect::test::model_campaign_document("/bin/true"), "campaign.json");
  config.phases[1].picks = "edge_steps";
  config.phases[1].batch_max = 8;  // room for every axis side
  return config;
}

double model(const CampaignConfig& config, const std::vector<double>& point) {
  return deflect::test::model_delta_v_inf(make_run_spec(config, point));
}

KnownRun settled(const CampaignConfig& config, const std::vector<double>& point) {
  const double dv = model(config, point);
  return {point, dv, true, config.in_window(dv)};
}

// One success inside the model's slab: Y_s0 3e5 Pa, Y_d0 100 Pa, |P_min| 1e3 Pa, porosity 0.1204,
// in the campaign's axis order.
std::vector<double> start_point(const CampaignConfig& config) {
  const std::map<std::string, double> values{{"Y_s0_Pa", 3e5}, {"Y_d0_Pa", 1e2}, {"neg_P_min_Pa", 1e3}, {"porosity", 0.1204}};
  std::vector<double> point;
  for (const auto& axis : config.axis_names) point.push_back(values.at(axis));
  return point;
}

const ScanPosition kEdgeScan{1, 0, 3};

}  // namespace

TEST_CASE("edge steps bracket each edge of the level set between a success and a miss", "[plan][edges]") {
  const auto config = edge_step_config();
  const auto& space = config.phases[1].space;
  const double tolerance = config.phases[1].edge_tolerance;
  std::vector<KnownRun> known{settled(config, start_point(config))};
  INFO("dV at the start: " << *known[0].delta_v_inf_m_s);
  REQUIRE(known[0].success);
  int scans = 0, probes = 0;
  for (; scans < 40; ++scans) {
    const ScanPlan plan = plan_scan(config, kEdgeScan, known);
    CHECK(plan.kind == "edge_steps");
    CHECK(plan_scan(config, kEdgeScan, known).points == plan.points);  // a function of the learned runs
    if (plan.points.empty()) break;
    for (const auto& edge : plan.summary.at("edges")) {
      if (edge.at("status") != "probed") continue;
      // The probe moves only its own axis away from the outermost success it starts from.
      const auto& point = plan.points.at(edge.at("pick").get<std::size_t>());
      const auto axis = static_cast<std::size_t>(
          std::find(config.axis_names.begin(), config.axis_names.end(), edge.at("axis").get<std::string>()) -
          config.axis_names.begin());
      // Its start: a success equal to the probe on every other axis, at the edge's "from" value.
      const bool from_a_success = std::any_of(known.begin(), known.end(), [&](const KnownRun& k) {
        const double from = edge.at("from").get<double>();  // mapped through the unit cube: round-off
        if (!k.success || std::abs(k.parameters[axis] - from) > 1e-12 * std::abs(from)) return false;
        for (std::size_t a = 0; a < point.size(); ++a)
          if (a != axis && k.parameters[a] != point[a]) return false;
        return true;
      });
      CHECK(from_a_success);
      CHECK(point[axis] != edge.at("from").get<double>());
    }
    for (const auto& point : plan.points) known.push_back(settled(config, point));
    probes += static_cast<int>(plan.points.size());
  }
  REQUIRE(scans < 40);  // every edge ends bracketed or at the search bound

  int interior = 0, at_bound = 0;
  for (const EdgeBracket& bracket : edge_brackets(space, known)) {
    REQUIRE(bracket.outermost);
    const auto ax = static_cast<Eigen::Index>(bracket.axis);
    const Eigen::VectorXd start = space.to_unit(std::span<const double>(known[*bracket.outermost].parameters));
    // The model along the probe line, by the unit coordinate of the bracket's axis.
    const auto in_window_at = [&](double u) {
      Eigen::VectorXd p = start;
      p(ax) = u;
      const Eigen::VectorXd physical = space.to_physical(std::span<const double>(p.data(), p.size()));
      return config.in_window(model(config, std::vector<double>(physical.data(), physical.data() + physical.size())));
    };
    const double bound = bracket.direction < 0 ? 0.0 : 1.0;
    CHECK(bracket.width_unit() <= tolerance);
    if (in_window_at(bound)) {
      // The window reaches the search bound on this line: nothing beyond to bracket.
      CHECK_FALSE(bracket.beyond_unit);
      ++at_bound;
      continue;
    }
    // The exact edge on the line: bisection of the model between the success and the bound.
    double inside = bracket.from_unit, outside = bound;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (inside + outside);
      (in_window_at(mid) ? inside : outside) = mid;
    }
    REQUIRE(bracket.beyond_unit);
    CHECK_FALSE(known[*bracket.beyond].success);
    const double low = std::min(bracket.from_unit, *bracket.beyond_unit), high = std::max(bracket.from_unit, *bracket.beyond_unit);
    std::cout << "edge " << config.axis_names[bracket.axis] << (bracket.direction < 0 ? " min" : " max")
              << ": exact " << inside << ", bracket [" << low << ", " << high << "] (unit)\n";
    CHECK(inside >= low - 1e-12);
    CHECK(inside <= high + 1e-12);
    ++interior;
  }
  std::cout << "edge steps: " << probes << " probes in " << scans << " scans; " << interior << " interior edges bracketed, "
            << at_bound << " at the search bound\n";
  // The model's slab crosses Y_s0 on both sides, Y_d0 and porosity on one: 4 interior edges.
  CHECK(interior == 4);
  CHECK(at_bound == 4);
}

TEST_CASE("an edge step waits for a probe that has not been learned, and starts from the search's outermost success",
          "[plan][edges]") {
  const auto config = edge_step_config();
  std::vector<KnownRun> known{settled(config, start_point(config))};
  const ScanPlan first = plan_scan(config, kEdgeScan, known);
  REQUIRE(!first.points.empty());
  // The first probes go edge_step (0.05 of the axis) outward from the success.
  const auto& space = config.phases[1].space;
  for (const auto& edge : first.summary.at("edges")) {
    if (edge.at("status") != "probed") continue;
    const auto& point = first.points.at(edge.at("pick").get<std::size_t>());
    const Eigen::VectorXd u = space.to_unit(std::span<const double>(point));
    const Eigen::VectorXd s = space.to_unit(std::span<const double>(known[0].parameters));
    CHECK(std::abs((u - s).norm() - config.phases[1].edge_step) < 1e-9);
  }
  // The same probes, planned but not yet learned: no side is probed twice.
  for (const auto& point : first.points) known.push_back({point, std::nullopt, false, false});
  const ScanPlan waiting = plan_scan(config, kEdgeScan, known);
  CHECK(waiting.points.empty());
  int pending = 0;
  for (const auto& edge : waiting.summary.at("edges")) pending += edge.at("status") == "probe pending";
  CHECK(pending == static_cast<int>(first.points.size()));
}

TEST_CASE("edge steps are a later phase's picks, with their step and tolerance in range", "[plan][edges][config]") {
  auto doc = deflect::test::model_campaign_document("/bin/true");
  doc["campaign"]["phases"][0]["picks"] = "edge_steps";
  CHECK_THROWS_WITH(campaign_config_from_json(doc, "c.json"), Catch::Contains("/picks"));
  doc = deflect::test::model_campaign_document("/bin/true");
  doc["campaign"]["phases"][1]["picks"] = "edge_steps";
  doc["campaign"]["phases"][1]["edge_step"] = 2.0;
  CHECK_THROWS_WITH(campaign_config_from_json(doc, "c.json"), Catch::Contains("/edge_step"));
  doc["campaign"]["phases"][1]["edge_step"] = 0.1;
  doc["campaign"]["phases"][1]["edge_tolerance"] = 0.0;
  CHECK_THROWS_WITH(campaign_config_from_json(doc, "c.json"), Catch::Contains("/edge_tolerance"));
  doc["campaign"]["phases"][1]["edge_tolerance"] = 0.02;
  const auto config = campaign_config_from_json(doc, "c.json");
  CHECK(config.phases[1].edge_step == 0.1);
  CHECK(config.phases[1].edge_tolerance == 0.02);
}
