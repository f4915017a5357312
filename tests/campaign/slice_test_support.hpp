#pragma once
// A synthetic impact run folder for the slice tests: a cubic lattice body (spacing 1 m, edges at
// ±half_extent + 0.5) whose top face is hit at impact_point = (0, half_extent, 0) by one particle
// moving along −y, snapshots written with the real snapshot writer and a result.json with the
// geometry the solver records. Fields are simple functions of the position, so a test can compute
// what every square of a picture must show.
#include "deflect/solver/output.hpp"

#include <nlohmann/json.hpp>

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

namespace deflect::test {

struct SyntheticRun {
  int half_extent = 5;            // lattice points at -n..n on each axis
  double density = 2000.0;        // [kg/m^3] with mass = density · 1 m^3: (m/ρ)^(1/3) = 1 m
  double impact_speed = 7000.0;   // [m/s]
  std::vector<double> times{0.0, 0.004};

  [[nodiscard]] std::array<double, 3> impact_point() const { return {0.0, static_cast<double>(half_extent), 0.0}; }
  // Damage grows with time and falls off with the distance r from the impact point.
  [[nodiscard]] double damage(double r, double t) const { return std::clamp(1.0 - r / (1.0 + 1e3 * t), 0.0, 1.0); }
  // Distension 1.25 (porosity 0.2) away from the impact, crushed towards 1 near it.
  [[nodiscard]] double distension(double r, double t) const { return 1.0 + 0.25 * std::clamp(r / (0.5 + 1e3 * t), 0.0, 1.0); }

  struct Particle {
    std::array<double, 3> x, v;
    bool ejecta = false;
  };
  [[nodiscard]] std::vector<Particle> particles(double t) const {
    std::vector<Particle> out;
    const auto p = impact_point();
    for (int i = -half_extent; i <= half_extent; ++i)
      for (int j = -half_extent; j <= half_extent; ++j)
        for (int k = -half_extent; k <= half_extent; ++k) {
          const std::array<double, 3> x{double(i), double(j), double(k)};
          const double r = std::sqrt(x[0] * x[0] + (x[1] - p[1]) * (x[1] - p[1]) + x[2] * x[2]);
          out.push_back({x, {0.0, -10.0 * std::exp(-r) * (t > 0 ? 1.0 : 0.0), 0.0}, false});
        }
    // The impactor: 2 m above the impact point at t = 0; later, three ejecta above the crater.
    if (t == 0.0) {
      out.push_back({{0.0, p[1] + 2.0, 0.0}, {0.0, -impact_speed, 0.0}, false});
    } else {
      for (int e = 0; e < 3; ++e) out.push_back({{e - 1.0, p[1] + 2.0 + e, 0.0}, {0.0, 50.0 + e, 0.0}, true});
    }
    return out;
  }

  void write(const std::filesystem::path& run_dir) const {
    std::filesystem::create_directories(run_dir / "snapshots");
    const auto p = impact_point();
    for (std::size_t s = 0; s < times.size(); ++s) {
      const double t = times[s];
      const auto all = particles(t);
      std::vector<std::int64_t> ids, ejecta;
      std::vector<double> x, v, m, rho, d, alpha;
      for (std::size_t n = 0; n < all.size(); ++n) {
        const auto& q = all[n];
        ids.push_back(static_cast<std::int64_t>(n));
        const double r = std::sqrt(q.x[0] * q.x[0] + (q.x[1] - p[1]) * (q.x[1] - p[1]) + q.x[2] * q.x[2]);
        for (int c = 0; c < 3; ++c) {
          x.push_back(q.x[static_cast<std::size_t>(c)]);
          v.push_back(q.v[static_cast<std::size_t>(c)]);
        }
        m.push_back(density);
        rho.push_back(density);
        d.push_back(damage(r, t));
        alpha.push_back(distension(r, t));
        ejecta.push_back(q.ejecta ? 1 : 0);
      }
      const std::vector<solver::output::FieldView> fields{{"position", "m", 3, x},     {"velocity", "m/s", 3, v},
                                                          {"mass", "kg", 1, m},        {"density", "kg/m^3", 1, rho},
                                                          {"damage", "1", 1, d},       {"distension", "1", 1, alpha}};
      const std::vector<solver::output::IntFieldView> int_fields{{"ejecta", ejecta}};
      char name[32];
      std::snprintf(name, sizeof name, "snap_%04zu.h5", s);
      solver::output::write_snapshot((run_dir / "snapshots" / name).string(), MPI_COMM_SELF, t, static_cast<std::int64_t>(s),
                                     ids, fields, int_fields, {{{"problem", "synthetic"}}, "test", "none", "impact"});
    }
    const nlohmann::json result = {
        {"status", "finished"},
        {"setup", {{"geometry", {{"impact_point_sim_m", p}, {"impactor_velocity_sim_m_s", {0.0, -impact_speed, 0.0}}}}}}};
    std::ofstream(run_dir / "result.json") << result.dump(2);
  }
};

}  // namespace deflect::test
