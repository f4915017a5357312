// Speed of one scan's planning numerics (ARCHITECTURE.md §7 budget: < 1 s on one core):
// fit a tree on 400 runs × 7 inputs, predict 10⁶ candidates, pick 16 of 10⁴ by best-candidate.
//   build/bench/bench_campaign_numerics
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

#include "deflect/sampling/best_candidate.hpp"
#include "deflect/sampling/designs.hpp"
#include "deflect/surrogate/regression_tree.hpp"

namespace {
using Clock = std::chrono::steady_clock;

// Best of several repeats, in milliseconds: the figure least disturbed by other load.
double best_ms(int repeats, const std::function<void()>& work) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto start = Clock::now();
    work();
    best = std::min(best, std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  return best;
}

double response(const double* u) {
  return std::sin(3.0 * u[0]) + u[1] * u[2] - 0.5 * u[3] + 0.2 * std::cos(5.0 * u[4]) + 0.1 * u[5] * u[6];
}
}  // namespace

int main() {
  using namespace deflect;
  sampling::ParameterSpace space;
  for (const char* name : {"Y_s0_Pa", "Y_d0_Pa", "G_s0_Pa", "G_d0_Pa", "neg_P_min_Pa", "neg_Pd_min_Pa"})
    space.add_axis({name, 1.0, 1e8, sampling::Scale::log, "Pa"});
  space.add_axis({"porosity", 0.1, 0.26, sampling::Scale::linear, ""});
  sampling::Rng rng(sampling::scan_seed(1, 0));
  const sampling::PointSet runs = sampling::random_design(space, 400, rng);
  Eigen::VectorXd dv(runs.rows());
  for (Eigen::Index i = 0; i < runs.rows(); ++i) dv[i] = response(runs.row(i).data());
  const sampling::PointSet candidates = sampling::random_design(space, 1'000'000, rng);
  const sampling::PointSet pool = candidates.topRows(10'000);

  surrogate::RegressionTree tree;
  const double fit_ms = best_ms(5, [&] { tree = surrogate::RegressionTree::fit(runs, dv, surrogate::TreeParams{34, 2, 1, 0, 0}); });
  Eigen::VectorXd predictions;
  const double predict_ms = best_ms(5, [&] { predictions = tree.predict(candidates); });
  sampling::Selection selection;
  const double select_ms = best_ms(5, [&] { selection = sampling::select_best_candidates(pool, runs, 16); });

  std::printf("campaign numerics (one core, best of 5)\n");
  std::printf("  fit tree, 400 samples x 7 dims (depth %d, %zu leaves) : %8.2f ms\n", tree.depth(), tree.leaf_count(), fit_ms);
  std::printf("  predict 1e6 candidates                              : %8.2f ms  (checksum %.6f)\n", predict_ms, predictions.mean());
  std::printf("  best-candidate: 16 of 1e4 beside 400 runs            : %8.2f ms  (smallest gap %.4f)\n", select_ms,
              selection.nearest_distance.back());
  std::printf("  total                                               : %8.2f ms  (budget 1000 ms)\n", fit_ms + predict_ms + select_ms);
  return fit_ms + predict_ms + select_ms < 1000.0 ? 0 : 1;
}
