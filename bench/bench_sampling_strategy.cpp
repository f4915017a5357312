// Sampling-strategy study: the whole adaptive loop (random start of 40, then scans of 16)
// against a cheap analytic stand-in for the solver, in the paper's 7-D mass-constrained
// space, with a known target window. Reports the fraction of each scan's runs that land in
// the window for random sampling, decision tree + best-candidate (the paper's method) and
// forest + best-candidate using the forest's spread.
//   build/bench/bench_sampling_strategy
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "deflect/sampling/best_candidate.hpp"
#include "deflect/sampling/designs.hpp"
#include "deflect/surrogate/candidates.hpp"

namespace {
using namespace deflect;

constexpr double target_dv = -0.01972, tolerance = 0.0007;  // inverse_test_setup.json, m/s
constexpr int initial_runs = 40, scans = 18, runs_per_scan = 16, campaigns = 8;

// Stand-in for the solver's ΔV∞ (m/s) at a unit-cube point. Weaker rock (low Y_s0) and higher
// porosity push more ejecta; the other axes enter weakly and with an interaction, so the
// target set is a curved 6-D sheet of thickness ~0.1 in the cube.
double stand_in_dv(const double* u) {
  const double s = 1.6 * (0.55 - u[0]) + 0.8 * (u[6] - 0.5) + 0.3 * std::sin(3.0 * u[4]) * u[1] +
                   1.0 * (u[2] - 0.5) * (u[3] - 0.5) + 0.15 * (u[5] - 0.5);
  return target_dv * std::exp(0.8 * s);
}
bool hits(double dv) { return std::abs(dv - target_dv) <= tolerance; }

sampling::ParameterSpace mass_constrained_space() {
  sampling::ParameterSpace space;
  space.add_axis({"Y_s0_Pa", 1e3, 1.5849e8, sampling::Scale::log, "Pa"})
      .add_axis({"Y_d0_Pa", 1e1, 1e6, sampling::Scale::log, "Pa"})
      .add_axis({"G_s0_Pa", 1e7, 1e11, sampling::Scale::log, "Pa"})
      .add_axis({"G_d0_Pa", 1e5, 1e12, sampling::Scale::log, "Pa"})
      .add_axis({"neg_P_min_Pa", 1e1, 1e8, sampling::Scale::log, "Pa"})
      .add_axis({"neg_Pd_min_Pa", 1e-1, 1e5, sampling::Scale::log, "Pa"})
      .add_axis({"porosity", 0.10, 0.26, sampling::Scale::linear, ""});
  space.add_constraint("Y_d0_Pa < Y_s0_Pa").add_constraint("G_d0_Pa < G_s0_Pa")
      .add_constraint("abs(neg_Pd_min_Pa) < abs(neg_P_min_Pa)");
  return space;
}

enum class Strategy { random, tree, forest };
const char* label(Strategy s) { return s == Strategy::random ? "random" : s == Strategy::tree ? "tree+BC" : "forest+BC"; }

// Plans one scan: candidates the surrogate puts in the window, then best-candidate against all runs.
sampling::PointSet plan_scan(Strategy strategy, const sampling::ParameterSpace& space, const sampling::PointSet& runs,
                             const Eigen::VectorXd& dv, sampling::Rng& rng, std::size_t& shortfall) {
  if (strategy == Strategy::random) return sampling::random_design(space, runs_per_scan, rng);
  const surrogate::UnitPointSampler sampler = [&](std::span<double> p) { sampling::draw_unit_point(space, rng, p); };
  surrogate::CandidateRequest request;
  request.window = {target_dv - tolerance, target_dv + tolerance};
  surrogate::CandidateSet set;
  if (strategy == Strategy::tree) {
    request.wanted = 10'000;
    request.max_draws = 1'000'000;
    set = surrogate::generate_candidates(surrogate::RegressionTree::fit(runs, dv, surrogate::TreeParams{34, 2, 1, 0, 0}),
                                         sampler, request);
  } else {
    surrogate::ForestParams params;
    params.tree_count = 30;
    params.seed = rng();
    request.wanted = 2'000;
    request.max_draws = 200'000;
    request.spread_multiplier = 0.5;
    set = surrogate::generate_candidates(surrogate::RandomForest::fit(runs, dv, params), sampler, request);
  }
  sampling::PointSet pool = set.points;
  if (set.found() < static_cast<std::size_t>(runs_per_scan)) {  // surrogate found too few: top up at random
    shortfall += runs_per_scan - set.found();
    const sampling::PointSet extra = sampling::random_design(space, runs_per_scan - set.found(), rng);
    pool.conservativeResize(runs_per_scan, Eigen::NoChange);
    pool.bottomRows(extra.rows()) = extra;
  }
  return sampling::take_rows(pool, sampling::select_best_candidates(pool, runs, runs_per_scan).indices);
}

}  // namespace

int main() {
  const sampling::ParameterSpace space = mass_constrained_space();
  {  // the window's share of the constrained space = the expected hit rate of random sampling
    sampling::Rng rng(99);
    const sampling::PointSet probe = sampling::random_design(space, 200'000, rng);
    int inside = 0;
    for (Eigen::Index i = 0; i < probe.rows(); ++i) inside += hits(stand_in_dv(probe.row(i).data()));
    std::printf("target window holds %.2f%% of the constrained 7-D space (200000-point Monte Carlo)\n",
                100.0 * inside / static_cast<double>(probe.rows()));
  }
  const Strategy strategies[] = {Strategy::random, Strategy::tree, Strategy::forest};
  // hit_count[strategy][scan] summed over campaigns
  std::vector<std::vector<int>> hit_count(3, std::vector<int>(scans + 1, 0));
  std::vector<std::size_t> shortfall(3, 0);
  for (int s = 0; s < 3; ++s)
    for (int campaign = 0; campaign < campaigns; ++campaign) {
      sampling::Rng rng(sampling::scan_seed(static_cast<std::uint64_t>(campaign), 0));
      sampling::PointSet runs = sampling::random_design(space, initial_runs, rng);  // same start for every strategy
      Eigen::VectorXd dv(runs.rows());
      for (Eigen::Index i = 0; i < runs.rows(); ++i) hit_count[s][0] += hits(dv[i] = stand_in_dv(runs.row(i).data()));
      for (int scan = 1; scan <= scans; ++scan) {
        sampling::Rng scan_rng(sampling::scan_seed(static_cast<std::uint64_t>(campaign), scan));
        const sampling::PointSet planned = plan_scan(strategies[s], space, runs, dv, scan_rng, shortfall[s]);
        const Eigen::Index old = runs.rows();
        runs.conservativeResize(old + planned.rows(), Eigen::NoChange);
        runs.bottomRows(planned.rows()) = planned;
        dv.conservativeResize(runs.rows());
        for (Eigen::Index i = old; i < runs.rows(); ++i) hit_count[s][scan] += hits(dv[i] = stand_in_dv(runs.row(i).data()));
      }
    }
  std::printf("\nfraction of runs in the window, mean over %d campaigns (scan 0 = random start of %d)\n", campaigns,
              initial_runs);
  std::printf("%6s %10s %10s %10s\n", "scan", label(strategies[0]), label(strategies[1]), label(strategies[2]));
  for (int scan = 0; scan <= scans; ++scan) {
    const double runs_in_scan = campaigns * (scan == 0 ? initial_runs : runs_per_scan);
    std::printf("%6d", scan);
    for (int s = 0; s < 3; ++s) std::printf(" %9.1f%%", 100.0 * hit_count[s][scan] / runs_in_scan);
    std::printf("\n");
  }
  const int total_runs = initial_runs + scans * runs_per_scan;
  std::printf("%6s", "all");
  for (int s = 0; s < 3; ++s) {
    int total = 0;
    for (const int h : hit_count[s]) total += h;
    std::printf(" %9.1f%%", 100.0 * total / (campaigns * static_cast<double>(total_runs)));
  }
  std::printf("\n%6s", "hits");
  for (int s = 0; s < 3; ++s) {
    int total = 0;
    for (const int h : hit_count[s]) total += h;
    std::printf(" %6.1f/%d", total / static_cast<double>(campaigns), total_runs);
  }
  std::printf("   (per campaign)\nrandom top-ups when a surrogate found < %d candidates: tree %zu, forest %zu runs\n",
              runs_per_scan, shortfall[1], shortfall[2]);
  std::printf("paper's real campaign: 37 of 338 runs (11%%) in its window\n");
  return 0;
}
