// One scan's plan: design or surrogate → candidates → best-candidate (docs/campaign.md, "Planning").
#include "deflect/campaign/plan.hpp"

#include "deflect/sampling/best_candidate.hpp"
#include "deflect/sampling/designs.hpp"
#include "deflect/sampling/random.hpp"
#include "deflect/surrogate/candidates.hpp"
#include "deflect/surrogate/forest.hpp"
#include "deflect/surrogate/regression_tree.hpp"

#include <algorithm>
#include <map>
#include <cmath>
#include <limits>
#include <optional>

namespace deflect::campaign {

namespace {

using sampling::PointSet;

PointSet to_unit_rows(const sampling::ParameterSpace& space, const std::vector<std::vector<double>>& physical) {
  PointSet out(static_cast<Eigen::Index>(physical.size()), static_cast<Eigen::Index>(space.dimension()));
  for (std::size_t r = 0; r < physical.size(); ++r) {
    const Eigen::VectorXd u = space.to_unit(physical[r]);
    out.row(static_cast<Eigen::Index>(r)) = u.transpose();
  }
  return out;
}

std::vector<std::vector<double>> to_physical_rows(const sampling::ParameterSpace& space, const PointSet& unit) {
  std::vector<std::vector<double>> out;
  for (Eigen::Index r = 0; r < unit.rows(); ++r) {
    const Eigen::VectorXd p = space.to_physical(std::span<const double>(unit.row(r).data(), space.dimension()));
    out.emplace_back(p.data(), p.data() + p.size());
  }
  return out;
}

PointSet stack(const PointSet& a, const PointSet& b) {
  if (a.rows() == 0) return b;
  if (b.rows() == 0) return a;
  PointSet out(a.rows() + b.rows(), a.cols());
  out.topRows(a.rows()) = a;
  out.bottomRows(b.rows()) = b;
  return out;
}

int clamp_to_budget(int wanted, int max_new_runs) { return max_new_runs < 0 ? wanted : std::min(wanted, max_new_runs); }

// Farthest-first picks from a fresh uniform pool: exploration when the surrogate offers too few.
PointSet explore(const sampling::ParameterSpace& space, sampling::Rng& rng, const PointSet& existing, std::size_t k) {
  const std::size_t pool_size = std::max<std::size_t>(200, 20 * k);
  const PointSet pool = sampling::random_design(space, pool_size, rng);
  return sampling::take_rows(pool, sampling::select_best_candidates(pool, existing, k).indices);
}

ScanPlan design_scan(const PhaseConfig& phase, sampling::Rng& rng, ScanPlan plan, int runs, const std::string& kind) {
  plan.kind = kind;
  if (runs <= 0) return plan;
  const auto n = static_cast<std::size_t>(runs);
  const PointSet unit = kind == "latin_hypercube" ? sampling::latin_hypercube(phase.space, n, rng)
                                                  : sampling::random_design(phase.space, n, rng);
  plan.points = to_physical_rows(phase.space, unit);
  return plan;
}

ScanPlan edge_step_scan(const PhaseConfig& phase, const std::vector<std::string>& axis_names, ScanPlan plan,
                        const std::vector<KnownRun>& known, int k_max) {
  plan.kind = "edge_steps";
  const std::size_t dims = phase.space.dimension();
  nlohmann::json edges = nlohmann::json::array();
  std::vector<std::vector<double>> points;
  for (const EdgeBracket& bracket : edge_brackets(phase.space, known)) {
    const std::size_t a = bracket.axis;
    nlohmann::json edge = {{"axis", axis_names[a]}, {"side", bracket.direction < 0 ? "min" : "max"}};
    if (!bracket.outermost) {
      edge["status"] = "no success";
      edges.push_back(edge);
      continue;
    }
    const double from = bracket.from_unit;
    edge["from"] = phase.space.to_physical(a, from);
    if (bracket.beyond_unit) edge["toward"] = phase.space.to_physical(a, *bracket.beyond_unit);
    edge["bracket_unit"] = bracket.width_unit();
    if (bracket.pending) {
      edge["status"] = "probe pending";
    } else if (bracket.width_unit() <= phase.edge_tolerance) {
      // Within the tolerance of a miss, or of the search bound (nothing to probe beyond it).
      edge["status"] = bracket.beyond_unit ? "bracketed" : "at the search bound";
    } else if (static_cast<int>(points.size()) >= k_max) {
      edge["status"] = "over the scan's budget";
    } else {
      Eigen::VectorXd probe = phase.space.to_unit(std::span<const double>(known[*bracket.outermost].parameters));
      const auto ax = static_cast<Eigen::Index>(a);
      // Outward, the step doubles with every success the line already has behind its outermost
      // one; toward a miss, bisection.
      const double step = phase.edge_step * std::ldexp(1.0, std::min(bracket.successes_behind, 20));
      probe(ax) = bracket.beyond_unit ? 0.5 * (from + *bracket.beyond_unit)
                                      : std::clamp(from + bracket.direction * step, 0.0, 1.0);
      if (!phase.space.satisfies_unit(std::span<const double>(probe.data(), dims))) {
        edge["status"] = "constrained";
      } else {
        // The other coordinates are copied from the run, not mapped back from the unit cube, so
        // the probe lies exactly on its line.
        std::vector<double> physical = known[*bracket.outermost].parameters;
        physical[a] = phase.space.to_physical(a, probe(ax));
        edge["status"] = "probed";
        edge["pick"] = static_cast<std::int64_t>(points.size());
        edge["probe"] = physical[a];
        points.push_back(std::move(physical));
      }
    }
    edges.push_back(edge);
  }
  plan.summary = {{"edges", edges}, {"edge_points", points}, {"edge_step_unit", phase.edge_step},
                  {"edge_tolerance_unit", phase.edge_tolerance}};
  plan.points = std::move(points);
  return plan;
}

}  // namespace

std::vector<ScanPosition> scan_sequence(const CampaignConfig& config) {
  std::vector<ScanPosition> out;
  int index = 0;
  for (std::size_t p = 0; p < config.phases.size(); ++p) {
    for (int s = 0; s < config.phases[p].scans; ++s) out.push_back({static_cast<int>(p), s, index++});
  }
  return out;
}

std::vector<EdgeBracket> edge_brackets(const sampling::ParameterSpace& space, const std::vector<KnownRun>& known) {
  const std::size_t dims = space.dimension();
  std::vector<Eigen::VectorXd> unit;
  unit.reserve(known.size());
  for (const auto& run : known) unit.push_back(space.to_unit(std::span<const double>(run.parameters)));
  constexpr double kSameCoordinate = 1e-9;  // [unit] other coordinates equal: on the probe line
  std::vector<EdgeBracket> out;
  for (std::size_t a = 0; a < dims; ++a) {
    const auto ax = static_cast<Eigen::Index>(a);
    for (const int direction : {-1, +1}) {
      EdgeBracket bracket;
      bracket.axis = a;
      bracket.direction = direction;
      for (std::size_t r = 0; r < known.size(); ++r) {
        if (!known[r].learned || !known[r].success) continue;
        if (!bracket.outermost || direction * (unit[r](ax) - unit[*bracket.outermost](ax)) > 0.0) bracket.outermost = r;
      }
      if (bracket.outermost) {
        const Eigen::VectorXd& s = unit[*bracket.outermost];
        bracket.from_unit = s(ax);
        for (std::size_t r = 0; r < known.size(); ++r) {
          if (r == *bracket.outermost) continue;
          bool on_line = true;
          for (Eigen::Index b = 0; b < static_cast<Eigen::Index>(dims) && on_line; ++b)
            on_line = b == ax || std::abs(unit[r](b) - s(b)) <= kSameCoordinate;
          if (!on_line) continue;
          if (direction * (unit[r](ax) - s(ax)) <= 0.0) {
            bracket.successes_behind += known[r].learned && known[r].success;
            continue;
          }
          if (!known[r].learned) bracket.pending = true;
          if (!bracket.beyond_unit || std::abs(unit[r](ax) - s(ax)) < std::abs(*bracket.beyond_unit - s(ax))) {
            bracket.beyond_unit = unit[r](ax);
            bracket.beyond = r;
          }
        }
      }
      out.push_back(bracket);
    }
  }
  return out;
}

ScanPlan plan_scan(const CampaignConfig& config, const ScanPosition& position, const std::vector<KnownRun>& known,
                   int max_new_runs) {
  const PhaseConfig& phase = config.phases.at(static_cast<std::size_t>(position.phase));
  ScanPlan plan;
  plan.position = position;
  plan.seed = sampling::scan_seed(config.seed, position.scan_index);
  sampling::Rng rng(plan.seed);

  if (position.scan_in_phase == 0 && phase.first_scan_runs > 0) {
    return design_scan(phase, rng, plan, clamp_to_budget(phase.first_scan_runs, max_new_runs), phase.first_scan_design);
  }

  if (phase.picks == "edge_steps") {
    return edge_step_scan(phase, config.axis_names, plan, known, clamp_to_budget(phase.batch_max, max_new_runs));
  }

  std::vector<std::vector<double>> all_points, trained_points;
  std::vector<double> targets;
  for (const auto& run : known) {
    all_points.push_back(run.parameters);
    if (run.delta_v_inf_m_s && std::isfinite(*run.delta_v_inf_m_s)) {
      trained_points.push_back(run.parameters);
      targets.push_back(*run.delta_v_inf_m_s);
    }
  }
  const PointSet existing = to_unit_rows(phase.space, all_points);
  const PointSet inputs = to_unit_rows(phase.space, trained_points);
  const Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(targets.data(), static_cast<Eigen::Index>(targets.size()));
  // A tree needs two distinct samples; below that the surrogate can say nothing.
  bool distinct = false;
  for (Eigen::Index r = 1; r < inputs.rows() && !distinct; ++r) distinct = !inputs.row(r).isApprox(inputs.row(0), 0.0);
  const int k_max = clamp_to_budget(phase.batch_max, max_new_runs);
  if (!distinct || k_max <= 0) {
    plan = design_scan(phase, rng, plan, k_max, "random");
    plan.summary = {{"fallback", "fewer than two distinct ended runs to learn from"},
                    {"training_runs", static_cast<std::int64_t>(targets.size())}};
    return plan;
  }

  const auto sampler = [&](std::span<double> p) { sampling::draw_unit_point(phase.space, rng, p); };
  surrogate::CandidateRequest request;
  request.window = {config.window_low(), config.window_high()};
  request.wanted = static_cast<std::size_t>(phase.candidates);
  request.max_draws = static_cast<std::size_t>(phase.max_candidate_draws);
  nlohmann::json summary = {{"model", config.surrogate.model}, {"training_runs", static_cast<std::int64_t>(targets.size())}};
  surrogate::CandidateSet pool;
  Eigen::VectorXd importances;
  if (config.surrogate.model == "forest") {
    surrogate::ForestParams params;
    params.tree_count = static_cast<std::size_t>(config.surrogate.trees);
    params.tree.max_depth = config.surrogate.max_depth;
    params.tree.min_samples_leaf = static_cast<std::size_t>(config.surrogate.min_samples_leaf);
    params.seed = rng();
    const auto forest = surrogate::RandomForest::fit(inputs, y, params);
    request.spread_multiplier = config.surrogate.spread_multiplier;
    pool = surrogate::generate_candidates(forest, sampler, request);
    importances = forest.feature_importances();
    summary["trees"] = config.surrogate.trees;
  } else {
    surrogate::TreeParams params;
    params.max_depth = config.surrogate.max_depth;
    params.min_samples_leaf = static_cast<std::size_t>(config.surrogate.min_samples_leaf);
    const auto tree = surrogate::RegressionTree::fit(inputs, y, params);
    pool = surrogate::generate_candidates(tree, sampler, request);
    importances = tree.feature_importances();
    summary["depth"] = tree.depth();
    summary["leaves"] = static_cast<std::int64_t>(tree.leaf_count());
    summary["tree"] = tree.to_json();
  }
  nlohmann::json importance_json = nlohmann::json::object();
  for (std::size_t a = 0; a < config.axis_names.size(); ++a) {
    importance_json[config.axis_names[a]] = importances(static_cast<Eigen::Index>(a));
  }
  summary["feature_importances"] = importance_json;
  summary["candidates_drawn"] = static_cast<std::int64_t>(pool.drawn);
  summary["candidates_found"] = static_cast<std::int64_t>(pool.found());
  summary["candidates_wanted"] = static_cast<std::int64_t>(pool.wanted);
  plan.candidate_count = static_cast<std::int64_t>(pool.found());

  if (phase.picks == "edges") {
    // Per axis the in-window candidates at the smallest and the largest value: the surrogate's
    // predicted extent of the level set, to be tested by runs.
    std::vector<Eigen::Index> rows;
    nlohmann::json edges = nlohmann::json::array();
    for (Eigen::Index a = 0; a < pool.points.cols() && pool.found() > 0; ++a) {
      Eigen::Index low = 0, high = 0;
      pool.points.col(a).minCoeff(&low);
      pool.points.col(a).maxCoeff(&high);
      for (const auto& [row, side] : {std::pair{low, "min"}, std::pair{high, "max"}}) {
        auto at = std::find(rows.begin(), rows.end(), row);
        if (at == rows.end() && static_cast<int>(rows.size()) < k_max) {
          rows.push_back(row);
          at = rows.end() - 1;
        }
        if (at != rows.end())
          edges.push_back({{"axis", config.axis_names[static_cast<std::size_t>(a)]}, {"side", side},
                           {"pick", static_cast<std::int64_t>(at - rows.begin())}});
      }
    }
    PointSet picks(static_cast<Eigen::Index>(rows.size()), pool.points.cols());
    for (std::size_t r = 0; r < rows.size(); ++r) picks.row(static_cast<Eigen::Index>(r)) = pool.points.row(rows[r]);
    summary["edges"] = edges;
    summary["edge_points"] = to_physical_rows(phase.space, picks);  // campaign axis order, physical
    summary["picked_from_candidates"] = static_cast<std::int64_t>(rows.size());
    plan.kind = "edges";
    plan.summary = summary;
    plan.points = to_physical_rows(phase.space, picks);
    return plan;
  }

  const int k = std::min(std::clamp(static_cast<int>(pool.found()), phase.batch_min, phase.batch_max), k_max);
  const auto from_pool = std::min<std::size_t>(static_cast<std::size_t>(k), pool.found());
  PointSet picks(0, static_cast<Eigen::Index>(phase.space.dimension()));
  double smallest_gap = std::numeric_limits<double>::infinity();
  if (from_pool > 0) {
    const auto selection = sampling::select_best_candidates(pool.points, existing, from_pool);
    picks = sampling::take_rows(pool.points, selection.indices);
    for (double d : selection.nearest_distance) smallest_gap = std::min(smallest_gap, d);
  }
  const auto explored = static_cast<std::size_t>(k) - from_pool;
  if (explored > 0) picks = stack(picks, explore(phase.space, rng, stack(existing, picks), explored));
  summary["picked_from_candidates"] = static_cast<std::int64_t>(from_pool);
  summary["exploration_picks"] = static_cast<std::int64_t>(explored);
  if (std::isfinite(smallest_gap)) summary["smallest_gap_unit"] = smallest_gap;
  plan.kind = "surrogate";
  plan.summary = summary;
  plan.points = to_physical_rows(phase.space, picks);
  return plan;
}

int concurrent_runs_of(const CampaignConfig& config) {
  const int per_run = std::max(1, config.launcher.ranks_per_run * config.launcher.threads_per_rank);
  return std::max(1, config.launcher.cores / per_run);
}

int overlap_runs_of(const CampaignConfig& config) { return config.overlap_scans ? concurrent_runs_of(config) : 0; }

std::set<std::int64_t> runs_learned_by(std::size_t scan_order, const std::vector<db::ScanRecord>& search_scans,
                                       const std::vector<db::RunRecord>& runs, int overlap_runs) {
  std::map<std::int64_t, std::size_t> order_of_scan;
  for (std::size_t s = 0; s < search_scans.size(); ++s) order_of_scan[search_scans[s].id] = s;
  std::set<std::int64_t> learned, previous;
  for (const auto& run : runs) {
    if (run.rerun_of) continue;
    const auto it = order_of_scan.find(run.scan_id);
    if (it == order_of_scan.end() || it->second >= scan_order) continue;
    learned.insert(run.id);
    if (it->second + 1 == scan_order) previous.insert(run.id);
  }
  int left_out = 0;
  for (auto it = previous.rbegin(); it != previous.rend() && left_out < overlap_runs; ++it, ++left_out) learned.erase(*it);
  return learned;
}

std::set<std::int64_t> runs_calibrating(const db::RunRecord& run, const std::vector<db::ScanRecord>& search_scans,
                                        const std::vector<db::RunRecord>& runs, int overlap_runs, int within_scan_lag) {
  if (run.rerun_of) return {};
  std::size_t order = search_scans.size();
  for (std::size_t s = 0; s < search_scans.size(); ++s)
    if (search_scans[s].id == run.scan_id) order = s;
  if (order == search_scans.size()) return {};
  auto set = runs_learned_by(order, search_scans, runs, overlap_runs);
  if (within_scan_lag <= 0) return set;
  std::vector<std::int64_t> own;  // the scan's runs in plan order, up to `run`
  for (const auto& other : runs)
    if (other.scan_id == run.scan_id && !other.rerun_of && other.id < run.id) own.push_back(other.id);
  std::sort(own.begin(), own.end());
  const auto lag = static_cast<std::size_t>(within_scan_lag);
  // the run's place is own.size(); place k was planned lag or more places before it when k + lag ≤ that
  for (std::size_t k = 0; k + lag <= own.size(); ++k) set.insert(own[k]);
  return set;
}

}  // namespace deflect::campaign
