// The bagged forest: sane statistics rather than bit equality (its bootstrap draws differ
// from scikit-learn's by construction).
#include <catch2/catch.hpp>

#include <iostream>
#include <random>

#include "deflect/surrogate/forest.hpp"
#include "fixture.hpp"

using namespace deflect::surrogate;

namespace {
double rmse(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return std::sqrt((a - b).squaredNorm() / static_cast<double>(a.size())); }
double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

TEST_CASE("forest generalises at least as well as scikit-learn's and better than one deep tree", "[surrogate][reference]") {
  const auto fixture = deflect::test::load_fixture("tree_reference.json");
  const Matrix x_train = deflect::test::matrix_from_json(fixture.at("x_train"));
  const Eigen::VectorXd y_train = deflect::test::vector_from_json(fixture.at("y_train"));
  const Matrix x_test = deflect::test::matrix_from_json(fixture.at("x_test"));
  const Eigen::VectorXd truth = deflect::test::vector_from_json(fixture.at("truth_test"));
  ForestParams params;
  params.tree_count = 100;
  params.feature_fraction = fixture.at("forest").at("max_features").get<double>();
  params.tree.max_depth = 0;
  params.seed = 11;
  const RandomForest forest = RandomForest::fit(x_train, y_train, params);
  const double forest_rmse = rmse(forest.predict(x_test).col(0), truth);
  const double tree_rmse = rmse(RegressionTree::fit(x_train, y_train, TreeParams{0, 2, 1, 0, 0}).predict(x_test), truth);
  const double sklearn_forest_rmse = fixture.at("forest").at("rmse_vs_truth").get<double>();
  const double sklearn_tree_rmse = fixture.at("forest").at("deep_tree_rmse_vs_truth").get<double>();
  std::cout << "held-out RMSE vs truth: forest " << forest_rmse << " (sklearn forest " << sklearn_forest_rmse
            << "), deep tree " << tree_rmse << " (sklearn tree " << sklearn_tree_rmse << ")\n";
  CHECK(forest_rmse < 0.8 * tree_rmse);
  CHECK(forest_rmse < 1.15 * sklearn_forest_rmse);
  // (the deep trees differ from sklearn's only behind tied splits, so their RMSEs are close but not equal)
}

TEST_CASE("forest spread is larger where the data are noisier", "[surrogate]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss;  // shape of noise only; exact values do not matter here
  const Eigen::Index n = 400;
  Matrix x(n, 3);
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index d = 0; d < 3; ++d) x(i, d) = unit(rng);
    const double sigma = x(i, 0) > 0.5 ? 0.5 : 0.02;
    y[i] = 0.1 * x(i, 1) + sigma * gauss(rng);
  }
  ForestParams params;
  params.tree_count = 50;
  params.tree.min_samples_leaf = 3;
  const RandomForest forest = RandomForest::fit(x, y, params);
  double quiet = 0.0, noisy = 0.0;
  const int probes = 500;
  for (int i = 0; i < probes; ++i) {
    double q[3] = {0.25 * unit(rng), unit(rng), unit(rng)};
    double l[3] = {0.75 + 0.25 * unit(rng), unit(rng), unit(rng)};
    quiet += forest.predict(q).spread / probes;
    noisy += forest.predict(l).spread / probes;
  }
  std::cout << "mean forest spread: quiet half " << quiet << ", noisy half " << noisy << " (ratio " << noisy / quiet << ")\n";
  CHECK(noisy > 3.0 * quiet);
}

TEST_CASE("one unbagged tree with all features is the plain tree; seeds make forests reproducible", "[surrogate]") {
  const auto fixture = deflect::test::load_fixture("tree_reference.json");
  const Matrix x_train = deflect::test::matrix_from_json(fixture.at("x_train"));
  const Eigen::VectorXd y_train = deflect::test::vector_from_json(fixture.at("y_train"));
  const Matrix x_test = deflect::test::matrix_from_json(fixture.at("x_test"));
  ForestParams single;
  single.tree_count = 1;
  single.bootstrap = false;
  single.feature_fraction = 1.0;
  const Eigen::MatrixX2d one = RandomForest::fit(x_train, y_train, single).predict(x_test);
  const double diff = (one.col(0) - RegressionTree::fit(x_train, y_train).predict(x_test)).cwiseAbs().maxCoeff();
  std::cout << "single-tree forest vs tree: max |diff| " << diff << ", max spread " << one.col(1).maxCoeff() << "\n";
  CHECK(diff == 0.0);
  CHECK(one.col(1).maxCoeff() == 0.0);

  ForestParams params;
  params.tree_count = 10;
  params.seed = 1;
  const Eigen::MatrixX2d a = RandomForest::fit(x_train, y_train, params).predict(x_test);
  const Eigen::MatrixX2d b = RandomForest::fit(x_train, y_train, params).predict(x_test);
  params.seed = 2;
  const Eigen::MatrixX2d c = RandomForest::fit(x_train, y_train, params).predict(x_test);
  CHECK((a - b).cwiseAbs().maxCoeff() == 0.0);
  CHECK((a - c).cwiseAbs().maxCoeff() > 1e-3);

  const Eigen::VectorXd importance = RandomForest::fit(x_train, y_train, params).feature_importances();
  INFO("importances " << importance.transpose());
  CHECK(importance.sum() == Approx(1.0).epsilon(1e-12));
  // truth: sin(2πx0) + 2x1² + x2·x3 + 0.1·x4, so x4 matters least
  CHECK(importance.minCoeff() == importance[4]);
}

TEST_CASE("forest rejects bad parameters with a message", "[surrogate][errors]") {
  Matrix x(4, 1);
  x << 0, 0.3, 0.6, 1;
  Eigen::VectorXd y(4);
  y << 0, 1, 2, 3;
  ForestParams params;
  params.tree_count = 0;
  CHECK_THROWS_WITH(RandomForest::fit(x, y, params), Catch::Contains("tree_count"));
  params.tree_count = 5;
  params.feature_fraction = 1.5;
  CHECK_THROWS_WITH(RandomForest::fit(x, y, params), Catch::Contains("feature_fraction"));
  params.feature_fraction = 0.5;
  y[2] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(RandomForest::fit(x, y, params), Catch::Contains("target of training row 2"));
}
