#include "deflect/solver/config.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace deflect::solver {

namespace {
std::string format_number(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}
}  // namespace

ConfigSection::ConfigSection(const nlohmann::json& node, std::string file, std::string pointer)
    : node_(&node), file_(std::move(file)), pointer_(std::move(pointer)) {
  if (!node.is_object() && !node.is_null()) {
    throw ConfigError(file_ + ": " + (pointer_.empty() ? "/" : pointer_) + ": expected a JSON object, got " +
                      node.type_name());
  }
}

bool ConfigSection::has(const std::string& key) const { return node_->is_object() && node_->contains(key); }

const nlohmann::json* ConfigSection::lookup(const std::string& key) {
  read_keys_.push_back(key);
  if (!has(key)) return nullptr;
  return &(*node_)[key];
}

void ConfigSection::fail(const std::string& key, const std::string& expected) const {
  std::string message = file_ + ": " + pointer_ + "/" + key + ": expected " + expected;
  if (has(key)) message += ", got " + (*node_)[key].dump();
  throw ConfigError(message);
}

double ConfigSection::number(const std::string& key, double min, double max, bool min_inclusive) {
  if (!has(key)) fail(key, "a number (required)");
  return number(key, 0.0, min, max, min_inclusive);
}

double ConfigSection::number(const std::string& key, double fallback, double min, double max, bool min_inclusive) {
  const auto* value = lookup(key);
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on std::string&& + std::string&& at -O3.
  std::string range = min_inclusive ? "[" : "(";
  range += format_number(min);
  range += ", ";
  range += format_number(max);
  range += "]";
  if (!value) return fallback;
  if (!value->is_number()) fail(key, "a number in " + range);
  const double x = value->get<double>();
  const bool below = min_inclusive ? x < min : x <= min;
  if (!std::isfinite(x) || below || x > max) fail(key, "a number in " + range);
  return x;
}

long ConfigSection::integer(const std::string& key, long fallback, long min, long max) {
  const auto* value = lookup(key);
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&& at -O3.
  std::string range = "[";
  range += std::to_string(min);
  range += ", ";
  range += std::to_string(max);
  range += "]";
  if (!value) return fallback;
  if (!value->is_number_integer()) fail(key, "an integer in " + range);
  const long x = value->get<long>();
  if (x < min || x > max) fail(key, "an integer in " + range);
  return x;
}

bool ConfigSection::boolean(const std::string& key, bool fallback) {
  const auto* value = lookup(key);
  if (!value) return fallback;
  if (!value->is_boolean()) fail(key, "true or false");
  return value->get<bool>();
}

std::string ConfigSection::choice(const std::string& key, const std::string& fallback,
                                  const std::vector<std::string>& allowed) {
  const auto* value = lookup(key);
  std::string options;
  for (const auto& a : allowed) options += (options.empty() ? "" : ", ") + a;
  if (!value) return fallback;
  if (!value->is_string() || std::find(allowed.begin(), allowed.end(), value->get<std::string>()) == allowed.end()) {
    fail(key, "one of " + options);
  }
  return value->get<std::string>();
}

std::string ConfigSection::text(const std::string& key, const std::string& fallback) {
  const auto* value = lookup(key);
  if (!value) return fallback;
  if (!value->is_string()) fail(key, "a string");
  return value->get<std::string>();
}

std::vector<double> ConfigSection::vector3(const std::string& key, const std::vector<double>& fallback) {
  const auto* value = lookup(key);
  if (!value) return fallback;
  if (!value->is_array() || value->size() != 3) fail(key, "an array of 3 numbers");
  std::vector<double> out;
  for (const auto& x : *value) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) fail(key, "an array of 3 finite numbers");
    out.push_back(x.get<double>());
  }
  return out;
}

ConfigSection ConfigSection::section(const std::string& key) {
  static const nlohmann::json empty = nlohmann::json::object();
  const auto* value = lookup(key);
  if (!value) return ConfigSection(empty, file_, pointer_ + "/" + key);
  if (!value->is_object()) fail(key, "a JSON object");
  return ConfigSection(*value, file_, pointer_ + "/" + key);
}

const nlohmann::json& ConfigSection::raw(const std::string& key) {
  static const nlohmann::json null_value;
  const auto* value = lookup(key);
  return value ? *value : null_value;
}

void ConfigSection::finish() const {
  if (!node_->is_object()) return;
  for (const auto& [key, value] : node_->items()) {
    if (!key.empty() && key[0] == '_') continue;  // comments
    if (std::find(read_keys_.begin(), read_keys_.end(), key) == read_keys_.end()) {
      std::string known;
      for (const auto& k : read_keys_) known += (known.empty() ? "" : ", ") + k;
      throw ConfigError(file_ + ": " + pointer_ + "/" + key + ": unknown key (allowed here: " + known + ")");
    }
  }
}

void check_body_speed(const ConfigSection& section, const std::string& key, double speed_m_s) {
  if (std::isfinite(speed_m_s) && speed_m_s > 0.0 && speed_m_s < max_body_speed_m_s) return;
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&& at -O3.
  std::string expected = "a velocity of magnitude in (0, ";
  expected += format_number(max_body_speed_m_s);
  expected += ") m/s (below 1 % of the speed of light: the solver is Newtonian)";
  section.fail(key, expected);
}

}  // namespace deflect::solver
