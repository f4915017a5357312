// The CART tree against scikit-learn's DecisionTreeRegressor on the same float32-exact data.
#include <catch2/catch.hpp>

#include <iostream>

#include "deflect/surrogate/regression_tree.hpp"
#include "fixture.hpp"

using namespace deflect::surrogate;

TEST_CASE("regression tree reproduces scikit-learn's DecisionTreeRegressor", "[surrogate][reference]") {
  const auto fixture = deflect::test::load_fixture("tree_reference.json");
  const Matrix x_train = deflect::test::matrix_from_json(fixture.at("x_train"));
  const Eigen::VectorXd y_train = deflect::test::vector_from_json(fixture.at("y_train"));
  const Matrix x_test = deflect::test::matrix_from_json(fixture.at("x_test"));

  for (const auto& config : fixture.at("trees")) {
    TreeParams params;
    params.max_depth = config.at("max_depth").get<int>();
    params.min_samples_leaf = config.at("min_samples_leaf").get<std::size_t>();
    params.min_samples_split = config.at("min_samples_split").get<std::size_t>();
    const RegressionTree tree = RegressionTree::fit(x_train, y_train, params);
    const Eigen::VectorXd test_reference = deflect::test::vector_from_json(config.at("test_predictions"));
    const Eigen::VectorXd train_reference = deflect::test::vector_from_json(config.at("train_predictions"));
    const Eigen::VectorXd importance_reference = deflect::test::vector_from_json(config.at("feature_importances"));
    // Compare only where scikit-learn's own answer does not depend on how it breaks ties.
    const Eigen::VectorXd tie_free = deflect::test::vector_from_json(config.at("test_tie_free"));
    const Eigen::VectorXd test_diff = (tree.predict(x_test) - test_reference).cwiseAbs();
    const double test_error = test_diff.cwiseProduct(tie_free).maxCoeff();
    const bool importances_comparable = config.at("importances_tie_free").get<bool>();
    const double train_error = (tree.predict(x_train) - train_reference).cwiseAbs().maxCoeff();
    const double importance_error = (tree.feature_importances() - importance_reference).cwiseAbs().maxCoeff();
    std::cout << "tree vs sklearn (max_depth=" << params.max_depth << ", min_leaf=" << params.min_samples_leaf
              << ", min_split=" << params.min_samples_split << "): nodes " << tree.nodes().size() << " vs "
              << config.at("node_count") << ", depth " << tree.depth() << " vs " << config.at("depth")
              << ", tie-free test points " << tie_free.sum() << "/" << tie_free.size()
              << ", max |prediction diff| test " << test_error << " train " << train_error
              << ", max |importance diff| " << importance_error
              << (importances_comparable ? "" : " (tie-dependent in sklearn, not compared)") << "\n";
    INFO("max_depth " << params.max_depth << " min_leaf " << params.min_samples_leaf);
    CHECK(tree.nodes().size() == config.at("node_count").get<std::size_t>());
    CHECK(tree.depth() == config.at("depth").get<int>());
    CHECK(test_error <= 1e-12);
    CHECK(train_error <= 1e-12);
    if (importances_comparable) CHECK(importance_error <= 1e-10);
    // Guard against a vacuous comparison; fully grown trees tie at most two-sample nodes.
    CHECK(tie_free.sum() >= 0.15 * static_cast<double>(tie_free.size()));
  }
}

TEST_CASE("regression tree honours depth and leaf-size limits and sends x <= t left", "[surrogate]") {
  Matrix x(6, 1);
  x << 0.0, 0.1, 0.2, 0.8, 0.9, 1.0;
  Eigen::VectorXd y(6);
  y << 1, 1, 1, 5, 5, 5;
  const RegressionTree stump = RegressionTree::fit(x, y, TreeParams{1, 2, 1, 0, 0});
  REQUIRE(stump.nodes().size() == 3);
  const double threshold = stump.nodes()[0].threshold;
  INFO("threshold " << threshold);
  CHECK(threshold == Approx(0.5).margin(1e-15));
  const double at_threshold[] = {threshold};
  CHECK(stump.predict(at_threshold) == 1.0);  // equality goes left

  const RegressionTree big_leaves = RegressionTree::fit(x, y, TreeParams{0, 2, 4, 0, 0});
  CHECK(big_leaves.nodes().size() == 1);  // any split would leave a child below 4 samples
}

TEST_CASE("regression tree rejects bad training data with a message", "[surrogate][errors]") {
  Matrix x(3, 2);
  x << 0, 0, 0.5, 0.5, 1, 1;
  Eigen::VectorXd y(3);
  y << 1, 2, 3;
  CHECK_THROWS_WITH(RegressionTree::fit(Matrix(0, 2), Eigen::VectorXd(0)), Catch::Contains("empty"));
  Eigen::VectorXd with_nan = y;
  with_nan[1] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(RegressionTree::fit(x, with_nan), Catch::Contains("target of training row 1"));
  CHECK_THROWS_WITH(RegressionTree::fit(x, Eigen::VectorXd(2)), Catch::Contains("3 input rows but 2 targets"));
  Matrix same(3, 2);
  same.setConstant(0.25);
  CHECK_THROWS_WITH(RegressionTree::fit(same, y), Catch::Contains("degenerate"));
  CHECK_THROWS_WITH(RegressionTree::fit(x, y, TreeParams{-1, 2, 1, 0, 0}), Catch::Contains("max_depth"));
  CHECK_THROWS_WITH(RegressionTree::fit(x, y, TreeParams{3, 2, 1, 5, 0}), Catch::Contains("max_features"));
  const double wrong_size[] = {0.1};
  CHECK_THROWS_WITH(RegressionTree::fit(x, y).predict(wrong_size), Catch::Contains("trained on 2"));
}
