#include "deflect/sampling/parameter_space.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace deflect::sampling {
namespace detail {

std::string trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

// %g, not std::to_string's %f: log axes span decades (1e-3 .. 1e-6 must not print as 0.000000).
std::string number_text(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}

struct Operand {
  std::string name;
  bool abs = false;
};

Operand parse_operand(const std::string& raw, const std::string& constraint_text) {
  const std::string text = trim(raw);
  if (text.rfind("abs(", 0) == 0) {
    if (text.back() != ')')
      throw std::invalid_argument("constraint '" + constraint_text + "': unbalanced abs( in '" + text + "'");
    return {trim(text.substr(4, text.size() - 5)), true};
  }
  return {text, false};
}

bool compare(double lhs, Comparison op, double rhs) {
  switch (op) {
    case Comparison::less: return lhs < rhs;
    case Comparison::less_equal: return lhs <= rhs;
    case Comparison::greater: return lhs > rhs;
    case Comparison::greater_equal: return lhs >= rhs;
  }
  return false;
}

// The range of |x| (or x) over an axis' interval.
std::pair<double, double> operand_range(const Axis& axis, bool abs) {
  if (!abs) return {axis.min, axis.max};
  if (axis.min <= 0.0 && axis.max >= 0.0) return {0.0, std::max(-axis.min, axis.max)};
  return {std::min(std::abs(axis.min), std::abs(axis.max)), std::max(std::abs(axis.min), std::abs(axis.max))};
}

}  // namespace detail

ParameterSpace& ParameterSpace::add_axis(Axis axis) {
  if (axis.name.empty()) throw std::invalid_argument("parameter space: an axis has an empty name");
  for (const auto& existing : axes_)
    if (existing.name == axis.name) throw std::invalid_argument("axis '" + axis.name + "' is defined twice");
  if (!std::isfinite(axis.min) || !std::isfinite(axis.max))
    throw std::invalid_argument("axis '" + axis.name + "': min and max must be finite");
  if (!(axis.min < axis.max))
    throw std::invalid_argument("axis '" + axis.name + "': min (" + detail::number_text(axis.min) +
                                ") must be less than max (" + detail::number_text(axis.max) + ")");
  if (axis.scale == Scale::log && axis.min <= 0.0)
    throw std::invalid_argument("axis '" + axis.name + "': a log axis needs positive bounds, min is " +
                                detail::number_text(axis.min));
  axes_.push_back(std::move(axis));
  return *this;
}

ParameterSpace& ParameterSpace::add_constraint(const std::string& text) {
  static constexpr std::pair<const char*, Comparison> operators[] = {
      {"<=", Comparison::less_equal}, {">=", Comparison::greater_equal},
      {"<", Comparison::less}, {">", Comparison::greater}};
  for (const auto& [symbol, op] : operators) {
    const auto position = text.find(symbol);
    if (position == std::string::npos) continue;
    const auto lhs = detail::parse_operand(text.substr(0, position), text);
    const auto rhs = detail::parse_operand(text.substr(position + std::string(symbol).size()), text);
    const auto resolve = [&](const detail::Operand& operand) {
      for (std::size_t i = 0; i < axes_.size(); ++i)
        if (axes_[i].name == operand.name) return i;
      throw std::invalid_argument("constraint '" + text + "': unknown axis '" + operand.name + "'");
    };
    Constraint constraint{resolve(lhs), lhs.abs, op, resolve(rhs), rhs.abs, detail::trim(text)};
    if (constraint.lhs_axis == constraint.rhs_axis)
      throw std::invalid_argument("constraint '" + text + "' compares axis '" + lhs.name + "' with itself");
    // Reject a constraint no point of the box can satisfy: "lhs < rhs" needs lhs's smallest
    // value below rhs's largest (mirrored for >).
    const auto [lhs_low, lhs_high] = detail::operand_range(axes_[constraint.lhs_axis], lhs.abs);
    const auto [rhs_low, rhs_high] = detail::operand_range(axes_[constraint.rhs_axis], rhs.abs);
    const bool feasible = (op == Comparison::less || op == Comparison::less_equal)
                              ? detail::compare(lhs_low, op, rhs_high)
                              : detail::compare(lhs_high, op, rhs_low);
    if (!feasible)
      throw std::invalid_argument("constraint '" + text + "' leaves no volume: axis '" + lhs.name + "' spans [" +
                                  detail::number_text(lhs_low) + ", " + detail::number_text(lhs_high) + "], axis '" +
                                  rhs.name + "' spans [" + detail::number_text(rhs_low) + ", " +
                                  detail::number_text(rhs_high) + "]");
    constraints_.push_back(std::move(constraint));
    return *this;
  }
  throw std::invalid_argument("constraint '" + text + "': expected 'a < b' with one of <, <=, >, >=");
}

std::size_t ParameterSpace::axis_index(const std::string& name) const {
  for (std::size_t i = 0; i < axes_.size(); ++i)
    if (axes_[i].name == name) return i;
  throw std::invalid_argument("parameter space has no axis '" + name + "'");
}

double ParameterSpace::to_physical(std::size_t axis, double unit) const {
  const Axis& a = axes_.at(axis);
  if (a.scale == Scale::log) {
    const double low = std::log10(a.min);
    return std::pow(10.0, low + unit * (std::log10(a.max) - low));
  }
  return a.min + unit * (a.max - a.min);
}

double ParameterSpace::to_unit(std::size_t axis, double physical) const {
  const Axis& a = axes_.at(axis);
  if (a.scale == Scale::log) {
    if (!(physical > 0.0))
      throw std::invalid_argument("axis '" + a.name + "' is logarithmic; value " + detail::number_text(physical) +
                                  " is not positive");
    const double low = std::log10(a.min);
    return (std::log10(physical) - low) / (std::log10(a.max) - low);
  }
  return (physical - a.min) / (a.max - a.min);
}

void ParameterSpace::check_point_size(std::size_t size) const {
  if (size != axes_.size())
    throw std::invalid_argument("point has " + std::to_string(size) + " coordinates, the space has " +
                                std::to_string(axes_.size()) + " axes");
}

Eigen::VectorXd ParameterSpace::to_physical(std::span<const double> unit_point) const {
  check_point_size(unit_point.size());
  Eigen::VectorXd result(static_cast<Eigen::Index>(axes_.size()));
  for (std::size_t i = 0; i < axes_.size(); ++i) result[static_cast<Eigen::Index>(i)] = to_physical(i, unit_point[i]);
  return result;
}

Eigen::VectorXd ParameterSpace::to_unit(std::span<const double> physical_point) const {
  check_point_size(physical_point.size());
  Eigen::VectorXd result(static_cast<Eigen::Index>(axes_.size()));
  for (std::size_t i = 0; i < axes_.size(); ++i) result[static_cast<Eigen::Index>(i)] = to_unit(i, physical_point[i]);
  return result;
}

PointSet ParameterSpace::to_physical(const PointSet& unit_points) const {
  check_point_size(static_cast<std::size_t>(unit_points.cols()));
  PointSet result(unit_points.rows(), unit_points.cols());
  for (Eigen::Index r = 0; r < unit_points.rows(); ++r)
    for (Eigen::Index c = 0; c < unit_points.cols(); ++c)
      result(r, c) = to_physical(static_cast<std::size_t>(c), unit_points(r, c));
  return result;
}

PointSet ParameterSpace::to_unit(const PointSet& physical_points) const {
  check_point_size(static_cast<std::size_t>(physical_points.cols()));
  PointSet result(physical_points.rows(), physical_points.cols());
  for (Eigen::Index r = 0; r < physical_points.rows(); ++r)
    for (Eigen::Index c = 0; c < physical_points.cols(); ++c)
      result(r, c) = to_unit(static_cast<std::size_t>(c), physical_points(r, c));
  return result;
}

bool ParameterSpace::satisfies_unit(std::span<const double> unit_point) const {
  for (const auto& c : constraints_) {
    double lhs = to_physical(c.lhs_axis, unit_point[c.lhs_axis]);
    double rhs = to_physical(c.rhs_axis, unit_point[c.rhs_axis]);
    if (c.lhs_abs) lhs = std::abs(lhs);
    if (c.rhs_abs) rhs = std::abs(rhs);
    if (!detail::compare(lhs, c.op, rhs)) return false;
  }
  return true;
}

std::string ParameterSpace::first_violation(std::span<const double> physical_point) const {
  check_point_size(physical_point.size());
  for (const auto& c : constraints_) {
    const double lhs = c.lhs_abs ? std::abs(physical_point[c.lhs_axis]) : physical_point[c.lhs_axis];
    const double rhs = c.rhs_abs ? std::abs(physical_point[c.rhs_axis]) : physical_point[c.rhs_axis];
    if (!detail::compare(lhs, c.op, rhs)) return c.text;
  }
  return "";
}

ParameterSpace space_from_json(const nlohmann::json& json) {
  if (!json.is_object()) throw std::invalid_argument("parameter space: expected a JSON object");
  for (const auto& [key, value] : json.items())
    if (key != "axes" && key != "constraints")
      throw std::invalid_argument("parameter space: unknown key '/" + key + "' (expected axes, constraints)");
  if (!json.contains("axes") || !json.at("axes").is_array() || json.at("axes").empty())
    throw std::invalid_argument("parameter space: '/axes' must be a non-empty array");
  ParameterSpace space;
  const auto& axes = json.at("axes");
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const std::string pointer = "/axes/" + std::to_string(i);
    const auto& entry = axes[i];
    if (!entry.is_object()) throw std::invalid_argument("parameter space: '" + pointer + "' must be an object");
    for (const auto& [key, value] : entry.items())
      if (key != "name" && key != "min" && key != "max" && key != "scale" && key != "unit")
        throw std::invalid_argument("parameter space: unknown key '" + pointer + "/" + key + "'");
    const auto require = [&](const char* key) -> const nlohmann::json& {
      if (!entry.contains(key)) throw std::invalid_argument("parameter space: '" + pointer + "/" + key + "' is missing");
      return entry.at(key);
    };
    if (!require("name").is_string()) throw std::invalid_argument("parameter space: '" + pointer + "/name' must be a string");
    Axis axis;
    axis.name = entry.at("name").get<std::string>();
    for (const char* bound : {"min", "max"})
      if (!require(bound).is_number())
        throw std::invalid_argument("parameter space: '" + pointer + "/" + bound + "' (axis '" + axis.name +
                                    "') must be a number");
    axis.min = entry.at("min").get<double>();
    axis.max = entry.at("max").get<double>();
    const std::string scale = entry.value("scale", std::string("linear"));
    if (scale == "log") axis.scale = Scale::log;
    else if (scale != "linear")
      throw std::invalid_argument("parameter space: '" + pointer + "/scale' (axis '" + axis.name +
                                  "') must be \"linear\" or \"log\", got \"" + scale + "\"");
    axis.unit = entry.value("unit", std::string());
    space.add_axis(std::move(axis));
  }
  if (json.contains("constraints")) {
    const auto& constraints = json.at("constraints");
    if (!constraints.is_array()) throw std::invalid_argument("parameter space: '/constraints' must be an array of strings");
    for (std::size_t i = 0; i < constraints.size(); ++i) {
      if (!constraints[i].is_string())
        throw std::invalid_argument("parameter space: '/constraints/" + std::to_string(i) + "' must be a string");
      space.add_constraint(constraints[i].get<std::string>());
    }
  }
  return space;
}

nlohmann::json space_to_json(const ParameterSpace& space) {
  nlohmann::json axes = nlohmann::json::array();
  for (const auto& axis : space.axes())
    axes.push_back({{"name", axis.name}, {"min", axis.min}, {"max", axis.max},
                    {"scale", axis.scale == Scale::log ? "log" : "linear"}, {"unit", axis.unit}});
  nlohmann::json constraints = nlohmann::json::array();
  for (const auto& constraint : space.constraints()) constraints.push_back(constraint.text);
  return {{"axes", axes}, {"constraints", constraints}};
}

}  // namespace deflect::sampling
