// "sphere_plate" (LAMMPS MACHDYN's impact3d geometry): the particle set equals the simple-cubic lattice
// count computed here independently, the neighbour count of the set-up equals a direct count over lattice
// offsets, momentum and energy are conserved through the impact, the projectile gives its momentum to the
// plate, and bad keys are refused with their JSON pointer.
#include "run_test_support.hpp"

#include "deflect/solver/config.hpp"
#include "deflect/solver/output.hpp"
#include "deflect/solver/run.hpp"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <iostream>
#include <set>
#include <sstream>

using namespace deflect;
using namespace deflect::test_run;

namespace {

/// The peer's problem (bench/peers/in.machdyn_ulsph_impact3d) with the lattice spacing and the plate's
/// half width as parameters; numerics as bench/configs/impact3d.json (fixed h, support 2.01 dx).
nlohmann::json plate_spec(double dx_m, double half_width_m, double t_end_s) {
  const double h_m = 1.005 * dx_m;
  return {{"problem", {{"type", "sphere_plate"}, {"spacing_m", dx_m}}},
          {"impactor",
           {{"centre_m", {-0.006, 0, 0}},
            {"radius_m", 0.005},
            {"velocity_m_s", {3100, 0, 0}},
            {"material",
             {{"name", "steel"},
              {"eos", {{"type", "linear"}, {"rho0_kg_m3", 7900}, {"c0_m_s", 4600}}},
              {"strength", {{"model", "von_mises"}, {"Y_Pa", 0.979e9}, {"G_Pa", 85.3e9}}}}}}},
          {"target",
           {{"lower_corner_m", {-0.0001, -half_width_m, -half_width_m}},
            {"upper_corner_m", {0.0021, half_width_m, half_width_m}},
            {"material",
             {{"name", "aluminium"},
              {"eos", {{"type", "linear"}, {"rho0_kg_m3", 2785}, {"c0_m_s", 5328}}},
              {"strength", {{"model", "von_mises"}, {"Y_Pa", 0.3e9}, {"G_Pa", 27.6e9}}}}}}},
          {"numerics",
           {{"kernel", "cubic_spline"},
            {"nodes_per_h", 1.005},
            {"h_min_m", h_m},
            {"h_max_m", h_m * (1.0 + 1e-9)},
            {"cfl", 0.44},
            {"viscosity", {{"linear", 1.0}, {"quadratic", 0.0}}},
            {"correct_velocity_gradient", false}}},
          {"controls",
           {{"t_end_s", t_end_s}, {"history_interval_s", 0.0}, {"checkpoint_interval_wall_s", 0},
            {"final_checkpoint", false}}}};
}

solver::SolveResult solve_spec(const ScratchDirectory& scratch, const nlohmann::json& spec) {
  const std::string path = scratch.file("plate.json");
  write_json(path, spec);
  solver::SolveRequest request;
  request.spec_path = path;
  request.out_dir = scratch.file("out");
  return solver::solve(request, MPI_COMM_WORLD);
}

/// Integer lattice indices (in units of dx, origin 0) of the sphere and the plate, counted with exact
/// integer arithmetic: sphere |n - c|^2 <= R^2 with 2c and 2R integers; plate lo <= n <= hi.
struct LatticeSet {
  std::vector<std::array<int, 3>> points;
  std::int64_t sphere = 0, plate = 0;
};
LatticeSet lattice_points(int twice_centre_x, int twice_radius, std::array<int, 2> plate_x, int plate_half_width) {
  LatticeSet set;
  const int reach = twice_radius / 2 + 1;
  for (int i = twice_centre_x / 2 - reach; i <= twice_centre_x / 2 + reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      for (int k = -reach; k <= reach; ++k) {
        const int ex = 2 * i - twice_centre_x, ey = 2 * j, ez = 2 * k;  // twice the offsets
        if (ex * ex + ey * ey + ez * ez <= twice_radius * twice_radius) {
          set.points.push_back({i, j, k});
          ++set.sphere;
        }
      }
  for (int i = plate_x[0]; i <= plate_x[1]; ++i)
    for (int j = -plate_half_width; j <= plate_half_width; ++j)
      for (int k = -plate_half_width; k <= plate_half_width; ++k) {
        set.points.push_back({i, j, k});
        ++set.plate;
      }
  return set;
}

/// Mean number of other lattice points within a support of `support_in_dx` lattice spacings.
double mean_lattice_neighbours(const LatticeSet& set, double support_in_dx) {
  const std::set<std::array<int, 3>> members(set.points.begin(), set.points.end());
  const int reach = static_cast<int>(std::ceil(support_in_dx));
  std::vector<std::array<int, 3>> offsets;
  for (int a = -reach; a <= reach; ++a)
    for (int b = -reach; b <= reach; ++b)
      for (int c = -reach; c <= reach; ++c) {
        const int d2 = a * a + b * b + c * c;
        if (d2 > 0 && d2 < support_in_dx * support_in_dx) offsets.push_back({a, b, c});
      }
  std::int64_t links = 0;
  for (const auto& p : set.points)
    for (const auto& o : offsets) links += members.count({p[0] + o[0], p[1] + o[1], p[2] + o[2]});
  return static_cast<double>(links) / static_cast<double>(set.points.size());
}

std::size_t column(const solver::output::HistoryData& history, const std::string& name) {
  for (std::size_t c = 0; c < history.names.size(); ++c)
    if (history.names[c] == name) return c;
  FAIL("history has no column " << name);
  return 0;
}

}  // namespace

TEST_CASE("sphere_plate at the peer's dx = 0.5 mm builds LAMMPS's lattice and neighbour count", "[run][plate]") {
  ScratchDirectory scratch;
  // One step of 1 ps: enough for the set-up, its first derivative evaluation and the t = 0 history row.
  const auto solved = solve_spec(scratch, plate_spec(0.0005, 0.0201, 1e-12));
  REQUIRE(solved.status == solver::RunStatus::finished);
  // Sphere centre -12 dx, radius 10 dx; plate x in [-0.2, 4.2] dx, y and z in [-40.2, 40.2] dx.
  const LatticeSet expected = lattice_points(-24, 20, {0, 4}, 40);
  const auto& particles = solved.result.at("setup").at("particles");
  std::cout << "sphere_plate dx = 0.5 mm: projectile " << particles.at("projectile") << " (lattice count "
            << expected.sphere << "), plate " << particles.at("plate") << " (" << expected.plate << "), total "
            << solved.result.at("particles") << " (LAMMPS impact3d: 36974)\n";
  CHECK(particles.at("projectile").get<std::int64_t>() == expected.sphere);
  CHECK(particles.at("plate").get<std::int64_t>() == expected.plate);
  CHECK(solved.result.at("particles").get<std::int64_t>() == expected.sphere + expected.plate);

  // Support 2 h = 2 * 1.005 dx = 2.01 dx, LAMMPS's kernel diameter.
  const auto history = solver::output::read_history_csv(scratch.file("out/history.h5"));
  const double deflect_neighbours = history.rows.front()[column(history, "mean_neighbours")];
  const double lattice_neighbours = mean_lattice_neighbours(expected, 2.01);
  std::ostringstream line;
  line.precision(10);
  line << "mean neighbours at t = 0: deflect " << deflect_neighbours << ", direct lattice count " << lattice_neighbours
       << " (LAMMPS c_nnave at step 0: 27.253043)\n";
  std::cout << line.str();
  CHECK(std::abs(deflect_neighbours - lattice_neighbours) < 1e-12 * lattice_neighbours);
}

TEST_CASE("sphere_plate conserves momentum and energy while the projectile drives the plate", "[run][plate]") {
  ScratchDirectory scratch;
  // dx = 2 mm, plate 22 x 22 mm: 81 + 242 particles; 3 us is ~50 steps, the sphere well into the plate.
  const double dx = 0.002;
  const auto solved = solve_spec(scratch, plate_spec(dx, 0.0101, 3e-6));
  REQUIRE(solved.status == solver::RunStatus::finished);
  const LatticeSet expected = lattice_points(-6, 5, {0, 1}, 5);
  const auto& particles = solved.result.at("setup").at("particles");
  INFO("particles: projectile " << particles.at("projectile") << " of " << expected.sphere << ", plate "
                                << particles.at("plate") << " of " << expected.plate);
  CHECK(particles.at("projectile").get<std::int64_t>() == expected.sphere);
  CHECK(particles.at("plate").get<std::int64_t>() == expected.plate);

  const auto history = solver::output::read_history_csv(scratch.file("out/history.h5"));
  REQUIRE(history.rows.size() > 10);
  const auto& first = history.rows.front();
  const auto& last = history.rows.back();
  const auto p_proj = column(history, "projectile_momentum"), p_plate = column(history, "plate_momentum");
  const auto p_total = column(history, "total_momentum_o"), energy = column(history, "total_energy");
  const auto v_proj = column(history, "projectile_velocity"), v_plate = column(history, "plate_velocity");
  const double p0 = first[p_total];
  double momentum_drift = 0.0, transverse = 0.0, energy_drift = 0.0, exchange_mismatch = 0.0;
  for (const auto& row : history.rows) {
    momentum_drift = std::max(momentum_drift, std::abs(row[p_total] - p0) / p0);
    transverse = std::max({transverse, std::abs(row[column(history, "momentum_y")]) / p0,
                           std::abs(row[column(history, "momentum_z")]) / p0});
    energy_drift = std::max(energy_drift, std::abs(row[energy] - first[energy]) / first[energy]);
    // What the projectile loses the plate gains.
    const double lost = first[p_proj] - row[p_proj], gained = row[p_plate] - first[p_plate];
    exchange_mismatch = std::max(exchange_mismatch, std::abs(lost - gained) / p0);
  }
  const double momentum_given = (last[p_plate] - first[p_plate]) / p0;
  std::cout << "sphere_plate dx = 2 mm, " << last[column(history, "step")] << " steps to 3 us: projectile "
            << first[v_proj] << " -> " << last[v_proj] << " m/s, plate " << first[v_plate] << " -> " << last[v_plate]
            << " m/s (" << momentum_given << " of the momentum); max relative drift: momentum " << momentum_drift
            << ", transverse momentum " << transverse << ", energy " << energy_drift << ", exchange mismatch "
            << exchange_mismatch << "\n";
  CHECK(momentum_drift < 1e-12);
  CHECK(transverse < 1e-12);
  CHECK(exchange_mismatch < 1e-12);
  CHECK(energy_drift < 1e-3);
  // The impact happened: the projectile lost and the plate gained a real share of the momentum.
  CHECK(last[v_proj] < first[v_proj]);
  CHECK(last[v_plate] > 0.0);
  CHECK(momentum_given > 0.05);
  CHECK(solved.result.at("metrics").at("plate_velocity_m_s").get<double>() == Approx(last[v_plate]).epsilon(1e-12));
  CHECK(solved.result.at("metrics").at("delta_v_m_s").get<double>() == Approx(last[v_plate]).epsilon(1e-12));
}

TEST_CASE("sphere_plate refuses bad keys naming the JSON pointer", "[run][plate]") {
  ScratchDirectory scratch;
  const auto spec = plate_spec(0.002, 0.0101, 1e-6);
  auto refusal = [&](const nlohmann::json& bad) -> std::string {
    try {
      solve_spec(scratch, bad);
    } catch (const solver::ConfigError& error) {
      return error.what();
    }
    return "accepted";
  };
  auto typo = spec;
  typo["impactor"]["radius"] = 0.005;
  CHECK_THAT(refusal(typo), Catch::Contains("plate.json: /impactor/radius: unknown key"));
  auto unknown_problem_key = spec;
  unknown_problem_key["problem"]["spacing"] = 0.001;
  CHECK_THAT(refusal(unknown_problem_key), Catch::Contains("/problem/spacing: unknown key"));
  auto negative_radius = spec;
  negative_radius["impactor"]["radius_m"] = -1.0;
  CHECK_THAT(refusal(negative_radius), Catch::Contains("/impactor/radius_m: expected a number in ("));
  auto no_corner = spec;
  no_corner["target"].erase("lower_corner_m");
  CHECK_THAT(refusal(no_corner), Catch::Contains("/target/lower_corner_m: expected an array of 3 numbers (required)"));
  auto inverted = spec;
  inverted["target"]["upper_corner_m"] = {-0.001, 0.01, 0.01};
  CHECK_THAT(refusal(inverted), Catch::Contains("/target/upper_corner_m"));
  auto overlapping = spec;
  overlapping["impactor"]["centre_m"] = {0.0, 0.0, 0.0};
  CHECK_THAT(refusal(overlapping), Catch::Contains("/impactor/centre_m: expected a sphere that shares no lattice point"));
  auto still = spec;
  still["impactor"]["velocity_m_s"] = {0, 0, 0};
  CHECK_THAT(refusal(still), Catch::Contains("/impactor/velocity_m_s: expected a velocity of magnitude in (0, ") &&
                                 Catch::Contains("got [0,0,0]"));
  auto bad_strength = spec;
  bad_strength["target"]["material"]["strength"]["Y"] = 1e8;
  CHECK_THAT(refusal(bad_strength), Catch::Contains("/target/material/strength/Y"));
  auto too_fine = spec;
  too_fine["problem"]["spacing_m"] = 1e-7;
  CHECK_THAT(refusal(too_fine), Catch::Contains("/problem/spacing_m: expected a spacing that puts at most 1e9"));
  auto no_material = spec;
  no_material["impactor"].erase("material");
  CHECK_THAT(refusal(no_material), Catch::Contains("/impactor/material: expected a material object (required)"));
}
