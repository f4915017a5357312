// A scan's surrogate is stored as JSON and must reload to identical predictions.
#include <catch2/catch.hpp>

#include <iostream>

#include "deflect/surrogate/forest.hpp"
#include "fixture.hpp"

using namespace deflect::surrogate;

TEST_CASE("tree and forest survive a JSON text round trip exactly", "[surrogate][json]") {
  const auto fixture = deflect::test::load_fixture("tree_reference.json");
  const Matrix x_train = deflect::test::matrix_from_json(fixture.at("x_train"));
  const Eigen::VectorXd y_train = deflect::test::vector_from_json(fixture.at("y_train"));
  const Matrix x_test = deflect::test::matrix_from_json(fixture.at("x_test"));

  const RegressionTree tree = RegressionTree::fit(x_train, y_train);
  const RegressionTree tree_back = RegressionTree::from_json(nlohmann::json::parse(tree.to_json().dump()));
  const double tree_diff = (tree.predict(x_test) - tree_back.predict(x_test)).cwiseAbs().maxCoeff();

  ForestParams params;
  params.tree_count = 20;
  params.seed = 3;
  const RandomForest forest = RandomForest::fit(x_train, y_train, params);
  const RandomForest forest_back = RandomForest::from_json(nlohmann::json::parse(forest.to_json().dump()));
  const double forest_diff = (forest.predict(x_test) - forest_back.predict(x_test)).cwiseAbs().maxCoeff();
  std::cout << "JSON round trip: max |tree diff| " << tree_diff << ", max |forest diff| " << forest_diff << "\n";
  CHECK(tree_diff == 0.0);
  CHECK(forest_diff == 0.0);
  CHECK(tree_back.nodes().size() == tree.nodes().size());

  nlohmann::json broken = tree.to_json();
  broken["nodes"]["left"][0] = 0;
  CHECK_THROWS_WITH(RegressionTree::from_json(broken), Catch::Contains("invalid children"));
  broken = tree.to_json();
  broken.erase("dimension");
  CHECK_THROWS_WITH(RegressionTree::from_json(broken), Catch::Contains("regression tree JSON"));
}
