#pragma once
// Reading the reference fixtures written by scripts/gen_reference_fixtures.py.
#include <nlohmann/json.hpp>

#include <fstream>
#include <stdexcept>
#include <string>

#include "deflect/surrogate/regression_tree.hpp"

namespace deflect::test {

inline nlohmann::json load_fixture(const std::string& name) {
  const std::string path = std::string(DEFLECT_FIXTURE_DIR) + "/" + name;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("missing fixture " + path + "; run /usr/bin/python3 scripts/gen_reference_fixtures.py");
  return nlohmann::json::parse(in);
}

inline surrogate::Matrix matrix_from_json(const nlohmann::json& rows) {
  surrogate::Matrix m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.at(0).size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  return m;
}

inline Eigen::VectorXd vector_from_json(const nlohmann::json& values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = values[static_cast<std::size_t>(i)].get<double>();
  return v;
}

}  // namespace deflect::test
