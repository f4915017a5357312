#include "deflect/surrogate/forest.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "deflect/surrogate/detail/random.hpp"
#include "deflect/surrogate/detail/validate.hpp"

namespace deflect::surrogate {

RandomForest RandomForest::fit(const Matrix& inputs, const Eigen::VectorXd& targets, const ForestParams& params) {
  if (params.tree_count == 0) throw std::invalid_argument("random forest: tree_count must be positive");
  if (!(params.feature_fraction > 0.0 && params.feature_fraction <= 1.0))
    throw std::invalid_argument("random forest: feature_fraction must lie in (0, 1], got " +
                                std::to_string(params.feature_fraction));
  detail::validate_training_set(inputs, targets);

  RandomForest forest;
  forest.params_ = params;
  const auto dimension = static_cast<double>(inputs.cols());
  const auto features = static_cast<std::size_t>(std::max(1.0, std::round(params.feature_fraction * dimension)));
  const auto rows = static_cast<std::size_t>(inputs.rows());
  detail::Rng rng(detail::splitmix64(params.seed));
  std::vector<std::size_t> sample(rows);
  forest.trees_.reserve(params.tree_count);
  for (std::size_t t = 0; t < params.tree_count; ++t) {
    if (params.bootstrap)
      for (auto& row : sample) row = detail::uniform_index(rng, rows);
    else
      std::iota(sample.begin(), sample.end(), std::size_t{0});
    TreeParams tree_params = params.tree;
    tree_params.max_features = features;
    tree_params.seed = rng();
    forest.trees_.push_back(RegressionTree::fit(inputs, targets, sample, tree_params));
  }
  return forest;
}

Prediction RandomForest::predict(std::span<const double> point) const {
  if (trees_.empty()) throw std::logic_error("random forest: predict called on an untrained forest");
  // Welford's update: one pass, no cancellation when the trees agree closely.
  double mean = 0.0, m2 = 0.0;
  std::size_t count = 0;
  for (const auto& tree : trees_) {
    const double value = tree.predict(point);
    ++count;
    const double delta = value - mean;
    mean += delta / static_cast<double>(count);
    m2 += delta * (value - mean);
  }
  return {mean, std::sqrt(m2 / static_cast<double>(count))};
}

Eigen::MatrixX2d RandomForest::predict(const Matrix& points) const {
  Eigen::MatrixX2d result(points.rows(), 2);
  for (Eigen::Index row = 0; row < points.rows(); ++row) {
    const Prediction p = predict(std::span<const double>(points.row(row).data(), static_cast<std::size_t>(points.cols())));
    result(row, 0) = p.mean;
    result(row, 1) = p.spread;
  }
  return result;
}

Eigen::VectorXd RandomForest::feature_importances() const {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dimension()));
  for (const auto& tree : trees_) sum += tree.feature_importances();
  return trees_.empty() ? sum : Eigen::VectorXd(sum / static_cast<double>(trees_.size()));
}

nlohmann::json RandomForest::to_json() const {
  nlohmann::json trees = nlohmann::json::array();
  for (const auto& tree : trees_) trees.push_back(tree.to_json());
  return {{"format", "deflect.random_forest"},
          {"version", 1},
          {"params",
           {{"tree_count", params_.tree_count},
            {"feature_fraction", params_.feature_fraction},
            {"bootstrap", params_.bootstrap},
            {"seed", params_.seed},
            {"tree", {{"max_depth", params_.tree.max_depth},
                      {"min_samples_split", params_.tree.min_samples_split},
                      {"min_samples_leaf", params_.tree.min_samples_leaf}}}}},
          {"trees", trees}};
}

RandomForest RandomForest::from_json(const nlohmann::json& json) {
  try {
    if (json.at("format").get<std::string>() != "deflect.random_forest")
      throw std::invalid_argument("random forest JSON: '/format' is not \"deflect.random_forest\"");
    if (json.at("version").get<int>() != 1)
      throw std::invalid_argument("random forest JSON: unsupported '/version' " + json.at("version").dump());
    RandomForest forest;
    const auto& params = json.at("params");
    forest.params_.tree_count = params.at("tree_count").get<std::size_t>();
    forest.params_.feature_fraction = params.at("feature_fraction").get<double>();
    forest.params_.bootstrap = params.at("bootstrap").get<bool>();
    forest.params_.seed = params.at("seed").get<std::uint64_t>();
    forest.params_.tree.max_depth = params.at("tree").at("max_depth").get<int>();
    forest.params_.tree.min_samples_split = params.at("tree").at("min_samples_split").get<std::size_t>();
    forest.params_.tree.min_samples_leaf = params.at("tree").at("min_samples_leaf").get<std::size_t>();
    for (const auto& tree : json.at("trees")) forest.trees_.push_back(RegressionTree::from_json(tree));
    if (forest.trees_.size() != forest.params_.tree_count)
      throw std::invalid_argument("random forest JSON: '/trees' holds " + std::to_string(forest.trees_.size()) +
                                  " trees, '/params/tree_count' says " + std::to_string(forest.params_.tree_count));
    for (const auto& tree : forest.trees_)
      if (tree.dimension() != forest.trees_.front().dimension())
        throw std::invalid_argument("random forest JSON: trees disagree on the input dimension");
    return forest;
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument(std::string("random forest JSON: ") + error.what());
  }
}

}  // namespace deflect::surrogate
