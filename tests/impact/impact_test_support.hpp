#pragma once
// Shared helpers of the impact tests: small configurations built in code.
#include "deflect/solver/impact/setup.hpp"

#include <filesystem>
#include <fstream>
#include <string>

namespace deflect::solver::impact::test {

inline std::string shape_path(const std::string& name) { return std::string(DEFLECT_SOURCE_DIR) + "/configs/shapes/" + name; }

inline std::string temp_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "deflect_impact_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

/// A problem whose impactor comes straight down (-z) onto the top of the body at `point`.
inline ProblemConfig vertical_problem(const Vec3& point, double spacing, double ratio = 1.0) {
  ProblemConfig p;
  p.impact_point_body = point;
  p.orbital_direction_body = Vec3::UnitZ();
  p.resolution.spacing_at_impact_m = spacing;
  p.resolution.shell_ratio = ratio;
  p.resolution.layout = ratio == 1.0 ? Layout::lattice : Layout::shells;
  return p;
}

inline ImpactorConfig small_impactor(double radius, const Vec3& velocity) {
  ImpactorConfig i;
  i.density_kg_m3 = 2700.0;
  i.mass_kg = 4.0 / 3.0 * 3.14159265358979323846 * radius * radius * radius * i.density_kg_m3;
  i.velocity_body_m_s = velocity;
  i.allow_under_resolved = true;
  return i;
}

}  // namespace deflect::solver::impact::test
