#pragma once
// Bagged forest of regression trees: each tree sees a bootstrap sample and tries a random
// subset of features per split; the forest predicts the mean over trees and, as a measure
// of its own uncertainty, the spread (standard deviation) of the trees' predictions.
#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "deflect/surrogate/regression_tree.hpp"

namespace deflect::surrogate {

struct ForestParams {
  std::size_t tree_count = 100;
  TreeParams tree;              ///< tree.max_features and tree.seed are set per tree from the fields below
  double feature_fraction = 0.5;  ///< features tried per split = max(1, round(fraction · d))
  bool bootstrap = true;
  std::uint64_t seed = 0;
};

struct Prediction {
  double mean = 0.0;
  double spread = 0.0;  ///< standard deviation across trees
};

class RandomForest {
 public:
  RandomForest() = default;
  /// Throws std::invalid_argument for the same bad input as RegressionTree::fit, and for
  /// tree_count == 0 or a feature_fraction outside (0, 1].
  static RandomForest fit(const Matrix& inputs, const Eigen::VectorXd& targets, const ForestParams& params = {});

  [[nodiscard]] Prediction predict(std::span<const double> point) const;
  /// Column 0: mean, column 1: spread.
  [[nodiscard]] Eigen::MatrixX2d predict(const Matrix& points) const;
  [[nodiscard]] Eigen::VectorXd feature_importances() const;  ///< mean over trees

  [[nodiscard]] const std::vector<RegressionTree>& trees() const { return trees_; }
  [[nodiscard]] std::size_t dimension() const { return trees_.empty() ? 0 : trees_.front().dimension(); }
  [[nodiscard]] const ForestParams& params() const { return params_; }

  [[nodiscard]] nlohmann::json to_json() const;
  static RandomForest from_json(const nlohmann::json& json);

 private:
  ForestParams params_;
  std::vector<RegressionTree> trees_;
};

}  // namespace deflect::surrogate
