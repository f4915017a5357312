#pragma once
// Candidate generation: draw points of the search space and keep those the surrogate
// predicts inside the target window.
//
// Leaf rule: surrogate/ must not include sampling/, so the space enters as a callback that
// fills one unit-cube point (constraints already honoured). The campaign passes e.g.
//   [&](std::span<double> p) { sampling::draw_unit_point(space, rng, p); }
#include <cstddef>
#include <functional>
#include <optional>
#include <span>

#include "deflect/surrogate/forest.hpp"
#include "deflect/surrogate/regression_tree.hpp"

namespace deflect::surrogate {

using UnitPointSampler = std::function<void(std::span<double> unit_point)>;
/// Predicted mean and spread at a unit-cube point (spread 0 for a single tree).
using Predictor = std::function<Prediction(std::span<const double> unit_point)>;

struct TargetWindow {
  double low = 0.0;
  double high = 0.0;
};

struct CandidateRequest {
  TargetWindow window;
  std::size_t wanted = 10'000;     ///< stop once this many are kept
  std::size_t max_draws = 1'000'000;  ///< give up after this many draws
  /// Keep a point when the window lies within spread_multiplier · spread of the predicted
  /// mean (0: the mean itself must lie in the window). Lets a forest propose points whose
  /// prediction is uncertain enough that they might hit.
  double spread_multiplier = 0.0;
  /// Optional cap: drop points whose spread exceeds this (a forest's wild guesses).
  std::optional<double> max_spread;
};

struct CandidateSet {
  Matrix points;               ///< kept unit-cube points, rows in draw order
  Eigen::VectorXd predictions;  ///< predicted mean per kept point
  Eigen::VectorXd spreads;      ///< predicted spread per kept point
  std::size_t drawn = 0;        ///< points drawn in total
  std::size_t wanted = 0;
  [[nodiscard]] std::size_t found() const { return static_cast<std::size_t>(points.rows()); }
  [[nodiscard]] bool complete() const { return found() >= wanted; }
};

/// Throws std::invalid_argument for an empty or inverted window, wanted == 0, max_draws <
/// wanted, or a negative spread multiplier. Returns fewer than `wanted` (complete() false)
/// when max_draws is exhausted — the caller reports how many were found.
[[nodiscard]] CandidateSet generate_candidates(const Predictor& predictor, std::size_t dimension,
                                               const UnitPointSampler& sampler, const CandidateRequest& request);
[[nodiscard]] CandidateSet generate_candidates(const RegressionTree& tree, const UnitPointSampler& sampler,
                                               const CandidateRequest& request);
[[nodiscard]] CandidateSet generate_candidates(const RandomForest& forest, const UnitPointSampler& sampler,
                                               const CandidateRequest& request);

}  // namespace deflect::surrogate
