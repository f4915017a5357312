// Planning scans: designs, surrogate scans, exploration, determinism from (seed, scan index).
#include "campaign_test_support.hpp"
#include "model_solver.hpp"

#include "deflect/campaign/config.hpp"
#include "deflect/campaign/plan.hpp"
#include "deflect/sampling/best_candidate.hpp"
#include "deflect/sampling/random.hpp"
#include "deflect/surrogate/regression_tree.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace deflect::campaign;
using nlohmann::json;

namespace {

CampaignConfig model_config() {
  return campaign_config_from_json(deflect::test::model_campaign_document("/bin/true"), "campaign.json");
}

// The model's exact ΔV∞ at a point (campaign axis order).
double truth(const CampaignConfig& config, const std::vector<double>& point) {
  return deflect::test::model_delta_v_inf(make_run_spec(config, point));
}

std::vector<KnownRun> learned(const CampaignConfig& config, const ScanPlan& plan) {
  std::vector<KnownRun> known;
  for (const auto& p : plan.points) known.push_back({p, truth(config, p)});
  return known;
}

double hit_fraction(const CampaignConfig& config, const std::vector<std::vector<double>>& points) {
  int hits = 0;
  for (const auto& p : points) hits += config.in_window(truth(config, p)) ? 1 : 0;
  return points.empty() ? 0.0 : static_cast<double>(hits) / static_cast<double>(points.size());
}

}  // namespace

TEST_CASE("the first scan is a random design in the constrained space, fixed by (seed, scan index)", "[plan]") {
  const auto config = model_config();
  const auto sequence = scan_sequence(config);
  REQUIRE(sequence.size() == 5);
  CHECK(sequence[3].phase == 1);
  CHECK(sequence[3].scan_in_phase == 0);
  CHECK(sequence[4].scan_index == 4);

  const auto a = plan_scan(config, sequence[0], {});
  const auto b = plan_scan(config, sequence[0], {});
  CHECK(a.kind == "random");
  REQUIRE(a.points.size() == 10);
  CHECK(a.points == b.points);  // bit for bit
  const auto& space = config.phases[0].space;
  for (const auto& p : a.points) {
    CHECK(space.first_violation(p).empty());
    for (std::size_t i = 0; i < p.size(); ++i) {
      CHECK(p[i] >= space.axes()[i].min);
      CHECK(p[i] <= space.axes()[i].max);
    }
  }
  // Another seed plans another scan.
  auto reseeded = config;
  reseeded.seed += 1;
  CHECK(plan_scan(reseeded, sequence[0], {}).points != a.points);
}

TEST_CASE("surrogate scans pick candidates predicted inside the window, spread out, reproducibly", "[plan]") {
  auto config = model_config();
  config.phases[0].first_scan_runs = 40;
  config.phases[0].batch_min = 8;
  config.phases[0].batch_max = 16;
  const auto sequence = scan_sequence(config);
  const auto first = plan_scan(config, sequence[0], {});
  auto known = learned(config, first);

  const auto second = plan_scan(config, sequence[1], known);
  const auto again = plan_scan(config, sequence[1], known);
  CHECK(second.kind == "surrogate");
  CHECK(second.points == again.points);
  CHECK(second.seed == deflect::sampling::scan_seed(config.seed, 1));
  CHECK(second.points.size() >= 8);
  CHECK(second.points.size() <= 16);
  CHECK(second.candidate_count == 2000);
  CHECK(second.summary.at("training_runs") == 40);

  const double random_rate = hit_fraction(config, first.points);
  const double second_rate = hit_fraction(config, second.points);
  // A third scan learns from both.
  for (auto& k : learned(config, second)) known.push_back(k);
  const auto third = plan_scan(config, sequence[2], known);
  const double third_rate = hit_fraction(config, third.points);
  INFO("hit rate: random design " << random_rate << ", surrogate scan 2 " << second_rate << ", scan 3 " << third_rate);
  std::cout << "plan: target-window hit rate, random design " << random_rate << ", surrogate scan 2 " << second_rate
            << ", surrogate scan 3 " << third_rate << "\n";
  // The mechanism, exactly: every pick taken from the candidate pool is predicted inside the window
  // by the tree stored in the scan's summary.
  const auto tree = deflect::surrogate::RegressionTree::from_json(second.summary.at("tree"));
  const auto from_pool = second.summary.at("picked_from_candidates").get<std::size_t>();
  for (std::size_t i = 0; i < from_pool; ++i) {
    const Eigen::VectorXd u = config.phases[0].space.to_unit(second.points[i]);
    CHECK(config.in_window(tree.predict(std::span<const double>(u.data(), 4))));
  }
  // The effect: a first tree on 40 random runs (4 inside the slab) proposes boxes only partly inside
  // it, so scan 2 alone is not better than chance here; with scan 2's results the tree sharpens.
  // Over both surrogate scans the hit rate must clearly beat the random design's.
  const double surrogate_rate = static_cast<double>(second.points.size()) * second_rate +
                                static_cast<double>(third.points.size()) * third_rate;
  const double combined = surrogate_rate / static_cast<double>(second.points.size() + third.points.size());
  INFO("combined surrogate hit rate " << combined);
  CHECK(combined >= 2.0 * random_rate);
  CHECK(third_rate >= 0.25);

  // Best-candidate spreads the picks: none coincides with an earlier run or another pick.
  const auto& space = config.phases[0].space;
  deflect::sampling::PointSet all(static_cast<Eigen::Index>(first.points.size() + second.points.size()), 4);
  Eigen::Index r = 0;
  for (const auto* plan : {&first, &second}) {
    for (const auto& p : plan->points) all.row(r++) = space.to_unit(p).transpose();
  }
  const double gap = deflect::sampling::min_pairwise_distance(all);
  INFO("smallest distance between runs (unit cube) " << gap);
  CHECK(gap > 1e-3);
}

TEST_CASE("exploration fills a batch the surrogate cannot fill, and the budget caps a scan", "[plan]") {
  auto config = model_config();
  const auto sequence = scan_sequence(config);
  const auto first = plan_scan(config, sequence[0], {});
  const auto known = learned(config, first);

  auto unreachable = config;  // a window no run comes near: the tree predicts nothing inside it
  unreachable.target_delta_v_m_s = 1.0;
  const auto explored = plan_scan(unreachable, sequence[1], known);
  CHECK(explored.candidate_count == 0);
  CHECK(explored.points.size() == static_cast<std::size_t>(config.phases[0].batch_min));
  CHECK(explored.summary.at("exploration_picks") == config.phases[0].batch_min);
  for (const auto& p : explored.points) CHECK(config.phases[0].space.first_violation(p).empty());

  CHECK(plan_scan(config, sequence[0], {}, 4).points.size() == 4);
  CHECK(plan_scan(config, sequence[1], known, 2).points.size() == 2);

  // Too little to learn from: a random scan of batch.max.
  const auto fallback = plan_scan(config, sequence[1], {known.front()});
  CHECK(fallback.kind == "random");
  CHECK(fallback.points.size() == static_cast<std::size_t>(config.phases[0].batch_max));
}

TEST_CASE("edge picks test the extremes of each axis among the candidates predicted inside the window", "[plan]") {
  auto config = model_config();
  config.phases[0].first_scan_runs = 40;
  config.phases[0].batch_max = 16;
  const auto sequence = scan_sequence(config);
  const auto first = plan_scan(config, sequence[0], {});
  const auto known = learned(config, first);
  auto edges_config = config;
  edges_config.phases[0].picks = "edges";
  const auto edges = plan_scan(edges_config, sequence[1], known);
  REQUIRE(edges.kind == "edges");
  const auto& listed = edges.summary.at("edges");
  CHECK(listed.size() == 2 * config.axis_names.size());  // a min and a max for every axis
  CHECK(edges.points.size() <= 2 * config.axis_names.size());
  CHECK(edges.points.size() >= 2);
  CHECK(edges.summary.at("edge_points").size() == edges.points.size());
  // Same seed and learned runs as the search's surrogate scan: same candidates, same tree.
  const auto tree = deflect::surrogate::RegressionTree::from_json(edges.summary.at("tree"));
  const auto& space = config.phases[0].space;
  std::vector<Eigen::VectorXd> unit;
  for (const auto& p : edges.points) {
    unit.push_back(space.to_unit(p));
    CHECK(config.in_window(tree.predict(std::span<const double>(unit.back().data(), 4))));
  }
  // Each edge pick is the pool's extreme on its axis, so no other pick (all from the pool) lies beyond it.
  for (const auto& edge : listed) {
    const auto axis = static_cast<Eigen::Index>(std::find(config.axis_names.begin(), config.axis_names.end(),
                                                          edge.at("axis").get<std::string>()) -
                                                config.axis_names.begin());
    const auto pick = edge.at("pick").get<std::size_t>();
    REQUIRE(pick < unit.size());
    for (const auto& other : unit) {
      if (edge.at("side") == "min") CHECK(unit[pick](axis) <= other(axis));
      else CHECK(unit[pick](axis) >= other(axis));
    }
  }
  std::cout << "edges: " << edges.points.size() << " runs for " << listed.size() << " axis sides from "
            << edges.candidate_count << " candidates\n";

  // The first phase cannot test edges: there is no surrogate yet.
  auto doc = deflect::test::model_campaign_document("/bin/true");
  doc["campaign"]["phases"][0]["picks"] = "edges";
  CHECK_THROWS_WITH(campaign_config_from_json(doc, "c.json"), Catch::Contains("/picks"));
}
