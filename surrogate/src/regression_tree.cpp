#include "deflect/surrogate/regression_tree.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "deflect/surrogate/detail/random.hpp"
#include "deflect/surrogate/detail/validate.hpp"

namespace deflect::surrogate {
namespace {

// Values closer than this count as equal when looking for a split, as in scikit-learn
// (FEATURE_THRESHOLD); on unit-cube inputs it is far below any meaningful resolution.
constexpr double feature_tolerance = 1e-7;
// A node this pure is a leaf (scikit-learn's EPSILON test).
constexpr double pure_impurity = std::numeric_limits<double>::epsilon();

void validate(const Matrix& inputs, const Eigen::VectorXd& targets, const TreeParams& params) {
  if (inputs.rows() == 0) throw std::invalid_argument("regression tree: the training set is empty");
  if (inputs.cols() == 0) throw std::invalid_argument("regression tree: the training inputs have no features");
  if (inputs.rows() != targets.size())
    throw std::invalid_argument("regression tree: " + std::to_string(inputs.rows()) + " input rows but " +
                                std::to_string(targets.size()) + " targets");
  for (Eigen::Index row = 0; row < inputs.rows(); ++row) {
    if (!std::isfinite(targets[row]))
      throw std::invalid_argument("regression tree: target of training row " + std::to_string(row) + " is not finite");
    if (!inputs.row(row).allFinite())
      throw std::invalid_argument("regression tree: input of training row " + std::to_string(row) + " is not finite");
  }
  if (params.max_depth < 0) throw std::invalid_argument("regression tree: max_depth must be >= 0 (0 = unlimited)");
  if (params.min_samples_leaf < 1) throw std::invalid_argument("regression tree: min_samples_leaf must be >= 1");
  if (params.min_samples_split < 2) throw std::invalid_argument("regression tree: min_samples_split must be >= 2");
  if (params.max_features > static_cast<std::size_t>(inputs.cols()))
    throw std::invalid_argument("regression tree: max_features (" + std::to_string(params.max_features) +
                                ") exceeds the number of features (" + std::to_string(inputs.cols()) + ")");
}

}  // namespace

class TreeBuilder {
 public:
  TreeBuilder(const Matrix& inputs, const Eigen::VectorXd& targets, std::vector<std::size_t> rows,
              const TreeParams& params, RegressionTree& tree)
      : inputs_(inputs), targets_(targets), rows_(std::move(rows)), params_(params), tree_(tree),
        rng_(detail::splitmix64(params.seed)) {}

  void build() { build_node(0, rows_.size(), 0); }

 private:
  struct Split {
    int feature = -1;
    double threshold = 0.0;
    double proxy = -std::numeric_limits<double>::infinity();
  };
  struct Entry {
    double value;
    double target;
  };

  int build_node(std::size_t start, std::size_t end, int depth) {
    const std::size_t count = end - start;
    double sum = 0.0, sum_sq = 0.0;
    for (std::size_t i = start; i < end; ++i) {
      const double y = targets_[static_cast<Eigen::Index>(rows_[i])];
      sum += y;
      sum_sq += y * y;
    }
    const double n = static_cast<double>(count);
    const double mean = sum / n;
    TreeNode node;
    node.value = mean;
    node.impurity = std::max(0.0, sum_sq / n - mean * mean);
    node.samples = n;
    const int index = static_cast<int>(tree_.nodes_.size());
    tree_.nodes_.push_back(node);

    const bool leaf = (params_.max_depth > 0 && depth >= params_.max_depth) || count < params_.min_samples_split ||
                      count < 2 * params_.min_samples_leaf || node.impurity <= pure_impurity;
    if (leaf) return index;
    const Split split = best_split(start, end, sum);
    if (split.feature < 0) return index;

    const auto middle = std::stable_partition(rows_.begin() + static_cast<std::ptrdiff_t>(start),
                                              rows_.begin() + static_cast<std::ptrdiff_t>(end), [&](std::size_t row) {
                                                return inputs_(static_cast<Eigen::Index>(row), split.feature) <=
                                                       split.threshold;
                                              });
    const auto mid = static_cast<std::size_t>(middle - rows_.begin());
    const int left = build_node(start, mid, depth + 1);
    const int right = build_node(mid, end, depth + 1);
    TreeNode& stored = tree_.nodes_[static_cast<std::size_t>(index)];
    stored.feature = split.feature;
    stored.threshold = split.threshold;
    stored.left = left;
    stored.right = right;
    return index;
  }

  Split best_split(std::size_t start, std::size_t end, double sum_total) {
    const auto dimension = static_cast<std::size_t>(inputs_.cols());
    std::vector<std::size_t> features(dimension);
    std::iota(features.begin(), features.end(), std::size_t{0});
    const std::size_t wanted = params_.max_features == 0 ? dimension : params_.max_features;
    // With every feature tried, equal improvements go to the lowest feature index (no RNG
    // involved); a random subset is drawn only when max_features asks for one.
    if (wanted < dimension)
      for (std::size_t i = dimension; i > 1; --i) std::swap(features[i - 1], features[detail::uniform_index(rng_, i)]);

    const std::size_t count = end - start;
    const std::size_t min_leaf = params_.min_samples_leaf;
    entries_.resize(count);
    Split best;
    std::size_t visited = 0;
    for (const std::size_t feature : features) {
      if (visited == wanted) break;
      for (std::size_t i = 0; i < count; ++i) {
        const auto row = static_cast<Eigen::Index>(rows_[start + i]);
        entries_[i] = {inputs_(row, static_cast<Eigen::Index>(feature)), targets_[row]};
      }
      std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) { return a.value < b.value; });
      // A constant feature does not count towards max_features (scikit-learn draws another).
      if (entries_.back().value <= entries_.front().value + feature_tolerance) continue;
      ++visited;
      double sum_left = 0.0;
      for (std::size_t position = 1; position < count; ++position) {
        sum_left += entries_[position - 1].target;
        if (entries_[position].value <= entries_[position - 1].value + feature_tolerance) continue;
        if (position < min_leaf || count - position < min_leaf) continue;
        const double sum_right = sum_total - sum_left;
        const double left_n = static_cast<double>(position);
        const double right_n = static_cast<double>(count - position);
        // Maximising this proxy maximises the variance reduction (the parent's terms are constant).
        const double proxy = sum_left * sum_left / left_n + sum_right * sum_right / right_n;
        if (proxy > best.proxy) {
          best.proxy = proxy;
          best.feature = static_cast<int>(feature);
          const double low = entries_[position - 1].value, high = entries_[position].value;
          best.threshold = low / 2.0 + high / 2.0;
          if (best.threshold == high || !std::isfinite(best.threshold)) best.threshold = low;
        }
      }
    }
    return best;
  }

  const Matrix& inputs_;
  const Eigen::VectorXd& targets_;
  std::vector<std::size_t> rows_;
  TreeParams params_;
  RegressionTree& tree_;
  detail::Rng rng_;
  std::vector<Entry> entries_;
};

namespace detail {

void validate_training_set(const Matrix& inputs, const Eigen::VectorXd& targets) {
  validate(inputs, targets, TreeParams{});
  bool all_rows_equal = true;
  for (Eigen::Index row = 1; row < inputs.rows() && all_rows_equal; ++row)
    all_rows_equal = (inputs.row(row).array() == inputs.row(0).array()).all();
  if (inputs.rows() < 2 || all_rows_equal)
    throw std::invalid_argument("regression tree: degenerate training set (" + std::to_string(inputs.rows()) +
                                " samples, all at the same input point); nothing to learn");
}

}  // namespace detail

RegressionTree RegressionTree::fit(const Matrix& inputs, const Eigen::VectorXd& targets, const TreeParams& params) {
  detail::validate_training_set(inputs, targets);
  std::vector<std::size_t> rows(static_cast<std::size_t>(inputs.rows()));
  std::iota(rows.begin(), rows.end(), std::size_t{0});
  return fit(inputs, targets, rows, params);
}

RegressionTree RegressionTree::fit(const Matrix& inputs, const Eigen::VectorXd& targets,
                                   std::span<const std::size_t> rows, const TreeParams& params) {
  validate(inputs, targets, params);
  if (rows.empty()) throw std::invalid_argument("regression tree: no training rows selected");
  for (const std::size_t row : rows)
    if (row >= static_cast<std::size_t>(inputs.rows()))
      throw std::invalid_argument("regression tree: training row " + std::to_string(row) + " is out of range");
  RegressionTree tree;
  tree.dimension_ = static_cast<std::size_t>(inputs.cols());
  tree.params_ = params;
  TreeBuilder(inputs, targets, std::vector<std::size_t>(rows.begin(), rows.end()), params, tree).build();
  return tree;
}

double RegressionTree::predict(std::span<const double> point) const {
  if (nodes_.empty()) throw std::logic_error("regression tree: predict called on an untrained tree");
  if (point.size() != dimension_)
    throw std::invalid_argument("regression tree: point has " + std::to_string(point.size()) +
                                " coordinates, the tree was trained on " + std::to_string(dimension_));
  const TreeNode* node = nodes_.data();
  while (node->feature >= 0)
    node = nodes_.data() + (point[static_cast<std::size_t>(node->feature)] <= node->threshold ? node->left : node->right);
  return node->value;
}

Eigen::VectorXd RegressionTree::predict(const Matrix& points) const {
  Eigen::VectorXd result(points.rows());
  for (Eigen::Index row = 0; row < points.rows(); ++row)
    result[row] = predict(std::span<const double>(points.row(row).data(), static_cast<std::size_t>(points.cols())));
  return result;
}

Eigen::VectorXd RegressionTree::feature_importances() const {
  Eigen::VectorXd importance = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dimension_));
  for (const TreeNode& node : nodes_) {
    if (node.feature < 0) continue;
    const TreeNode& left = nodes_[static_cast<std::size_t>(node.left)];
    const TreeNode& right = nodes_[static_cast<std::size_t>(node.right)];
    importance[node.feature] +=
        node.samples * node.impurity - left.samples * left.impurity - right.samples * right.impurity;
  }
  const double total = importance.sum();
  if (total > 0.0) importance /= total;
  return importance;
}

std::size_t RegressionTree::leaf_count() const {
  return static_cast<std::size_t>(std::count_if(nodes_.begin(), nodes_.end(), [](const TreeNode& n) { return n.feature < 0; }));
}

int RegressionTree::depth() const {
  if (nodes_.empty()) return 0;
  std::vector<int> level(nodes_.size(), 0);
  int deepest = 0;
  // Children always follow their parent in the node array (depth-first build).
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    deepest = std::max(deepest, level[i]);
    if (nodes_[i].feature >= 0) {
      level[static_cast<std::size_t>(nodes_[i].left)] = level[i] + 1;
      level[static_cast<std::size_t>(nodes_[i].right)] = level[i] + 1;
    }
  }
  return deepest;
}

nlohmann::json RegressionTree::to_json() const {
  nlohmann::json feature = nlohmann::json::array(), threshold = nlohmann::json::array(), left = nlohmann::json::array(),
                 right = nlohmann::json::array(), value = nlohmann::json::array(), impurity = nlohmann::json::array(),
                 samples = nlohmann::json::array();
  for (const TreeNode& node : nodes_) {
    feature.push_back(node.feature);
    threshold.push_back(node.threshold);
    left.push_back(node.left);
    right.push_back(node.right);
    value.push_back(node.value);
    impurity.push_back(node.impurity);
    samples.push_back(node.samples);
  }
  return {{"format", "deflect.regression_tree"},
          {"version", 1},
          {"dimension", dimension_},
          {"params",
           {{"max_depth", params_.max_depth},
            {"min_samples_split", params_.min_samples_split},
            {"min_samples_leaf", params_.min_samples_leaf},
            {"max_features", params_.max_features},
            {"seed", params_.seed}}},
          {"nodes",
           {{"feature", feature}, {"threshold", threshold}, {"left", left}, {"right", right},
            {"value", value}, {"impurity", impurity}, {"samples", samples}}}};
}

RegressionTree RegressionTree::from_json(const nlohmann::json& json) {
  try {
    if (json.at("format").get<std::string>() != "deflect.regression_tree")
      throw std::invalid_argument("regression tree JSON: '/format' is not \"deflect.regression_tree\"");
    if (json.at("version").get<int>() != 1)
      throw std::invalid_argument("regression tree JSON: unsupported '/version' " + json.at("version").dump());
    RegressionTree tree;
    tree.dimension_ = json.at("dimension").get<std::size_t>();
    const auto& params = json.at("params");
    tree.params_.max_depth = params.at("max_depth").get<int>();
    tree.params_.min_samples_split = params.at("min_samples_split").get<std::size_t>();
    tree.params_.min_samples_leaf = params.at("min_samples_leaf").get<std::size_t>();
    tree.params_.max_features = params.at("max_features").get<std::size_t>();
    tree.params_.seed = params.at("seed").get<std::uint64_t>();
    const auto& nodes = json.at("nodes");
    const std::size_t count = nodes.at("feature").size();
    for (const char* key : {"threshold", "left", "right", "value", "impurity", "samples"})
      if (nodes.at(key).size() != count)
        throw std::invalid_argument(std::string("regression tree JSON: '/nodes/") + key + "' has the wrong length");
    if (count == 0) throw std::invalid_argument("regression tree JSON: '/nodes' is empty");
    tree.nodes_.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
      TreeNode& node = tree.nodes_[i];
      node.feature = nodes["feature"][i].get<int>();
      node.threshold = nodes["threshold"][i].get<double>();
      node.left = nodes["left"][i].get<int>();
      node.right = nodes["right"][i].get<int>();
      node.value = nodes["value"][i].get<double>();
      node.impurity = nodes["impurity"][i].get<double>();
      node.samples = nodes["samples"][i].get<double>();
      if (node.feature >= static_cast<int>(tree.dimension_))
        throw std::invalid_argument("regression tree JSON: node " + std::to_string(i) + " splits on a missing feature");
      // Children must come later, which also rules out cycles.
      if (node.feature >= 0 && (node.left <= static_cast<int>(i) || node.right <= static_cast<int>(i) ||
                                node.left >= static_cast<int>(count) || node.right >= static_cast<int>(count)))
        throw std::invalid_argument("regression tree JSON: node " + std::to_string(i) + " has invalid children");
    }
    return tree;
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument(std::string("regression tree JSON: ") + error.what());
  }
}

}  // namespace deflect::surrogate
