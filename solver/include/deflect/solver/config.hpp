#pragma once
// Reading JSON configs so that every error names the file, the JSON pointer and what was
// expected, and unknown keys are refused instead of silently ignored.
#include <nlohmann/json.hpp>

#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace deflect::solver {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A view of one JSON object inside a config file. Reads are checked; `finish()` rejects keys that
/// no read asked for.
class ConfigSection {
 public:
  ConfigSection(const nlohmann::json& node, std::string file, std::string pointer);

  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  bool has(const std::string& key) const;

  double number(const std::string& key, double fallback, double min, double max, bool min_inclusive = true);
  double number(const std::string& key, double min, double max, bool min_inclusive = true);  // required
  long integer(const std::string& key, long fallback, long min, long max);
  bool boolean(const std::string& key, bool fallback);
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed);
  std::string text(const std::string& key, const std::string& fallback);
  std::vector<double> vector3(const std::string& key, const std::vector<double>& fallback);
  ConfigSection section(const std::string& key);  // empty object when absent
  const nlohmann::json& raw(const std::string& key);

  /// Throws if the object holds keys that were never read ("_comment"-style keys starting with '_' are allowed).
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& expected) const;

 private:
  const nlohmann::json* node_;
  std::string file_;
  std::string pointer_;
  std::vector<std::string> read_keys_;
  const nlohmann::json* lookup(const std::string& key);
};

/// The largest speed a spec may give a body: 1 % of the speed of light. The solver is Newtonian; at
/// 0.01 c the relativistic correction to the kinetic energy is 3/4 (v/c)^2 = 7.5e-5 of it, at 0.1 c
/// already 0.8 %. (Real impacts are below 1e5 m/s; a faster value is a unit slip.)
inline constexpr double max_body_speed_m_s = 0.01 * 299792458.0;

/// Refuses (ConfigError naming file, pointer and range) a speed that is zero, not finite or not below
/// max_body_speed_m_s.
void check_body_speed(const ConfigSection& section, const std::string& key, double speed_m_s);

/// Parses a JSON file; a syntax error names the file, line and column, a key given twice in one object
/// is refused naming its JSON pointer. All failures are ConfigError.
nlohmann::json read_json_file(const std::string& path);
/// The same for text in memory; `name` stands for the file in messages.
nlohmann::json parse_json_text(const std::string& text, const std::string& name);

}  // namespace deflect::solver
