#pragma once
// A campaign's search space: named axes (linear or log10) and order constraints between them.
//
// Two coordinate systems:
//   physical — the axis values in their units (Pa, dimensionless porosity, ...);
//   unit     — the normalised cube [0, 1]^d every sampler, tree and distance works in.
// A log axis maps through log10, so equal unit steps are equal factors.
#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace deflect::sampling {

enum class Scale { linear, log };

struct Axis {
  std::string name;
  double min = 0.0;
  double max = 1.0;
  Scale scale = Scale::linear;
  std::string unit;
};

enum class Comparison { less, less_equal, greater, greater_equal };

/// `[abs(]lhs[)] OP [abs(]rhs[)]` between two axes of the same space.
struct Constraint {
  std::size_t lhs_axis = 0;
  bool lhs_abs = false;
  Comparison op = Comparison::less;
  std::size_t rhs_axis = 0;
  bool rhs_abs = false;
  std::string text;  ///< as written, for messages
};

/// Rows are points. Row-major so a point is contiguous (k-d tree and tree predictions read rows).
using PointSet = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class ParameterSpace {
 public:
  ParameterSpace() = default;

  /// Throws std::invalid_argument naming the axis when min >= max, a bound is not finite,
  /// a log axis has a non-positive bound, or the name is empty or already used.
  ParameterSpace& add_axis(Axis axis);

  /// Parses e.g. "Y_d0_Pa < Y_s0_Pa" or "abs(neg_Pd_min_Pa) < abs(neg_P_min_Pa)".
  /// Operators: <, <=, >, >=. Throws naming the unknown axis, and when the two axes' ranges
  /// make the constraint impossible everywhere (no volume left).
  ParameterSpace& add_constraint(const std::string& text);

  [[nodiscard]] std::size_t dimension() const { return axes_.size(); }
  [[nodiscard]] const std::vector<Axis>& axes() const { return axes_; }
  [[nodiscard]] const std::vector<Constraint>& constraints() const { return constraints_; }
  /// Index of the axis called `name`; throws std::invalid_argument naming it when absent.
  [[nodiscard]] std::size_t axis_index(const std::string& name) const;

  /// Physical value of a unit coordinate on one axis (u is not clamped).
  [[nodiscard]] double to_physical(std::size_t axis, double unit) const;
  [[nodiscard]] double to_unit(std::size_t axis, double physical) const;
  [[nodiscard]] Eigen::VectorXd to_physical(std::span<const double> unit_point) const;
  [[nodiscard]] Eigen::VectorXd to_unit(std::span<const double> physical_point) const;
  [[nodiscard]] PointSet to_physical(const PointSet& unit_points) const;
  [[nodiscard]] PointSet to_unit(const PointSet& physical_points) const;

  /// True when every constraint holds for a point given in unit coordinates.
  [[nodiscard]] bool satisfies_unit(std::span<const double> unit_point) const;
  /// Name of the first constraint violated by a physical point, or "" when all hold.
  [[nodiscard]] std::string first_violation(std::span<const double> physical_point) const;

 private:
  void check_point_size(std::size_t size) const;
  std::vector<Axis> axes_;
  std::vector<Constraint> constraints_;
};

/// JSON form used by campaign configs:
/// {"axes": [{"name": "Y_s0_Pa", "min": 1e3, "max": 1e6, "scale": "log", "unit": "Pa"}, ...],
///  "constraints": ["Y_d0_Pa < Y_s0_Pa", ...]}
/// Unknown keys are rejected; errors name the JSON pointer and the axis.
[[nodiscard]] ParameterSpace space_from_json(const nlohmann::json& json);
[[nodiscard]] nlohmann::json space_to_json(const ParameterSpace& space);

}  // namespace deflect::sampling
