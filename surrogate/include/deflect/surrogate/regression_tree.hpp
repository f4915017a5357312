#pragma once
// CART regression tree (Breiman et al. 1984) for the campaign's surrogate of ΔV(inputs).
//
// Inputs are the normalised unit-cube coordinates the sampler works in (log axes already in
// log10), so thresholds and importances are comparable across axes. Splits maximise the
// variance reduction; a threshold is the midpoint between two neighbouring distinct values
// and `x[feature] <= threshold` goes left — the same rules as scikit-learn's
// DecisionTreeRegressor, which the reference tests compare against.
#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace deflect::surrogate {

/// Rows are samples (the same layout as deflect::sampling::PointSet).
using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct TreeParams {
  int max_depth = 34;                 ///< the paper's tree; 0 means unlimited
  std::size_t min_samples_split = 2;  ///< a node with fewer samples is a leaf
  std::size_t min_samples_leaf = 1;   ///< no split may leave a child with fewer
  std::size_t max_features = 0;       ///< features tried per split, drawn at random; 0 = all
  std::uint64_t seed = 0;             ///< drives the feature draw and the order features are tried
};

struct TreeNode {
  int feature = -1;  ///< -1 for a leaf
  double threshold = 0.0;
  int left = -1;
  int right = -1;
  double value = 0.0;     ///< mean target of the node's samples
  double impurity = 0.0;  ///< variance of the node's samples
  double samples = 0.0;   ///< number of (bootstrap) samples reaching the node
};

class RegressionTree {
 public:
  RegressionTree() = default;

  /// Throws std::invalid_argument on an empty training set, mismatched sizes, a non-finite
  /// input or target (the message gives the row), or invalid parameters.
  static RegressionTree fit(const Matrix& inputs, const Eigen::VectorXd& targets, const TreeParams& params = {});
  /// Fit on the rows listed in `rows` (repeats allowed: a bootstrap sample).
  static RegressionTree fit(const Matrix& inputs, const Eigen::VectorXd& targets, std::span<const std::size_t> rows,
                            const TreeParams& params);

  [[nodiscard]] double predict(std::span<const double> point) const;
  [[nodiscard]] Eigen::VectorXd predict(const Matrix& points) const;

  /// Total variance reduction contributed by each feature, normalised to sum 1 (all zeros
  /// for a single-leaf tree).
  [[nodiscard]] Eigen::VectorXd feature_importances() const;

  [[nodiscard]] std::size_t dimension() const { return dimension_; }
  [[nodiscard]] const std::vector<TreeNode>& nodes() const { return nodes_; }
  [[nodiscard]] std::size_t leaf_count() const;
  [[nodiscard]] int depth() const;
  [[nodiscard]] const TreeParams& params() const { return params_; }
  [[nodiscard]] bool empty() const { return nodes_.empty(); }

  /// Exact round trip: doubles are written with round-trip precision.
  [[nodiscard]] nlohmann::json to_json() const;
  static RegressionTree from_json(const nlohmann::json& json);

 private:
  friend class TreeBuilder;
  std::size_t dimension_ = 0;
  TreeParams params_;
  std::vector<TreeNode> nodes_;
};

}  // namespace deflect::surrogate
