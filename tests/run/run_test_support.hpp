#pragma once
// Shared by the run-contract tests: scratch folders, a small sphere-collision spec, running the
// `deflect` executable, and comparing two histories column by column.
#include "deflect/solver/output.hpp"

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

namespace deflect::test_run {

namespace fs = std::filesystem;

class ScratchDirectory {
 public:
  ScratchDirectory() {
    std::string pattern = (fs::temp_directory_path() / "deflect-run-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  ScratchDirectory(const ScratchDirectory&) = delete;
  ScratchDirectory& operator=(const ScratchDirectory&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

inline void write_json(const std::string& path, const nlohmann::json& value) {
  std::ofstream out(path);
  out << value.dump(2) << "\n";
}

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  return nlohmann::json::parse(in);
}

/// A 1 m basalt sphere hit by a 0.3 m aluminium sphere at 1 km/s (Tillotson, no strength): ~560
/// particles, ~200 steps per ms of simulated time, about a second per ms on one core.
inline nlohmann::json sphere_spec(double t_end_s = 1e-3) {
  return {{"description", "run-contract test problem"},
          {"problem",
           {{"type", "sphere_collision"}, {"spacing_m", 0.2}, {"target_radius_m", 1.0},
            {"orbital_direction", {0, 0, -1}}}},
          {"target",
           {{"density_kg_m3", 2700},
            {"material", {{"name", "rock"}, {"eos", {{"type", "tillotson"}, {"material", "basalt"}}}}}}},
          {"impactor",
           {{"radius_m", 0.3},
            {"density_kg_m3", 2700},
            {"velocity_m_s", {0, 0, -1000}},
            {"material", {{"name", "aluminium"}, {"eos", {{"type", "tillotson"}, {"material", "aluminium"}}}}}}},
          {"numerics", {{"kernel", "cubic_spline"}}},
          {"controls", {{"t_end_s", t_end_s}, {"history_interval_s", 2e-5}, {"checkpoint_interval_steps", 40}}}};
}

/// Runs `command` through the shell; returns its exit status (or 128 + signal).
inline int run_shell(const std::string& command) {
  const int status = std::system(command.c_str());
  if (status == -1) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

struct HistoryDifference {
  std::size_t rows_a = 0, rows_b = 0;
  double worst_relative = 0.0;  // max over columns of max |a - b| / max |a|
  std::string worst_column;
};

/// Compares two histories row by row over every column but "wall_time" (which measures the machine).
/// A column's differences are measured against the largest magnitude of any column with the same unit
/// (so a conserved quantity that stays at round-off, e.g. momentum across the impact direction, is
/// measured against the momentum scale of the run, not against its own round-off).
inline HistoryDifference compare_histories(const solver::output::HistoryData& a, const solver::output::HistoryData& b) {
  HistoryDifference d;
  d.rows_a = a.rows.size();
  d.rows_b = b.rows.size();
  if (a.names != b.names || d.rows_a != d.rows_b) {
    d.worst_relative = INFINITY;
    d.worst_column = "(shape)";
    return d;
  }
  std::map<std::string, double> unit_scale;
  for (std::size_t c = 0; c < a.names.size(); ++c)
    for (const auto& row : a.rows)
      if (std::isfinite(row[c])) unit_scale[a.units[c]] = std::max(unit_scale[a.units[c]], std::abs(row[c]));
  for (std::size_t c = 0; c < a.names.size(); ++c) {
    if (a.names[c] == "wall_time") continue;
    double worst = 0.0;
    for (std::size_t r = 0; r < d.rows_a; ++r) {
      const double x = a.rows[r][c], y = b.rows[r][c];
      if (std::isnan(x) && std::isnan(y)) continue;
      worst = std::max(worst, std::abs(x - y));
    }
    const double scale = unit_scale[a.units[c]];
    const double relative = scale > 0 ? worst / scale : worst;
    if (d.worst_column.empty() || relative > d.worst_relative) {
      d.worst_relative = relative;
      d.worst_column = a.names[c];
    }
  }
  return d;
}

}  // namespace deflect::test_run
