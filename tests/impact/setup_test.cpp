// Impact set-up: frames, refusals of bad input, the graded particle layout (spacing law, mass
// against V rho_solid (1 - phi)), rank-count independence and the paper's Itokawa configuration.
#include "deflect/solver/impact/particle_setup.hpp"
#include "impact_test_support.hpp"

#include <catch2/catch.hpp>

#include <iostream>

#include <nanoflann.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

using namespace deflect::solver;
using namespace deflect::solver::impact;
using Catch::Contains;

namespace {
struct CandidateCloud {  // nanoflann adaptor
  const std::vector<Candidate>& c;
  std::size_t kdtree_get_point_count() const { return c.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return c[i].position[static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
nlohmann::json paper_problem(double spacing, double ratio) {
  return nlohmann::json::parse(R"({
    "shape": {"file": "configs/shapes/itokawa_low.obj", "units": "km", "scale_to_volume_m3": 276386},
    "frame": {"origin": "file"},
    "impact_point_m": [0.0557, 29.025, -16.14], "impact_point_tolerance_m": 10,
    "orbital_direction": [0, 1, 0],
    "resolution": {"spacing_at_impact_m": )" + std::to_string(spacing) + R"(, "shell_ratio": )" +
                               std::to_string(ratio) + R"(},
    "ejecta": {"min_height_m": 1.0, "escape_speed_m_s": 0.05}})");
}
nlohmann::json paper_impactor() {
  return nlohmann::json::parse(R"({"material": {"name": "aluminium"}, "mass_kg": 612, "density_kg_m3": 2700,
    "velocity_m_s": [-12, -6314, 3511], "particles_per_radius": 3, "allow_under_resolved": true})");
}
ImpactSetup from_json(const nlohmann::json& problem, const nlohmann::json& impactor) {
  return impact_setup_from_json(ConfigSection(problem, "spec.json", "/problem"),
                                ConfigSection(impactor, "spec.json", "/impactor"), {DEFLECT_SOURCE_DIR});
}
}  // namespace

TEST_CASE("rotation_between maps the impactor direction to -z and keeps angles", "[impact][setup]") {
  const Vec3 v = Vec3(-12.0, -6314.0, 3511.0).normalized();
  const Eigen::Matrix3d r = rotation_between(v, -Vec3::UnitZ());
  CHECK((r * v + Vec3::UnitZ()).norm() < 1e-15);
  CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-15);
  CHECK(r.determinant() == Approx(1.0).epsilon(1e-15));
  const Eigen::Matrix3d flip = rotation_between(Vec3::UnitZ(), -Vec3::UnitZ());
  CHECK((flip * Vec3::UnitZ() + Vec3::UnitZ()).norm() < 1e-15);
  CHECK(flip.determinant() == Approx(1.0).epsilon(1e-15));
}

TEST_CASE("lattice set-up in a box: counts and mass exact, fields consistent", "[impact][setup]") {
  ProblemConfig problem = test::vertical_problem(Vec3(0.5, 0.5, 5.0), 1.0);
  ImpactorConfig impactor = test::small_impactor(1.0 / 3.0 * 3.0, Vec3(0, 0, -1000));
  impactor.allow_under_resolved = false;
  problem.resolution.spacing_at_impact_m = 1.0 / 3.0;  // 3 per impactor radius: accepted as is
  problem.resolution.layout = Layout::lattice;
  problem.impact_point_body = Vec3(1.0 / 6.0, 1.0 / 6.0, 5.0);
  const ImpactSetup setup = make_impact_setup(make_box_mesh(Vec3(-5, -5, -5), Vec3(5, 5, 5)), problem, impactor);
  const TargetMaterialState target{2650.0, 0.2, 0.0};
  SetupSummary summary;
  const ParticleStore store = build_initial_particles(setup, target, 1.2, 0, 1, &summary);
  std::cout << "box lattice: " << summary.target_particles << " target + " << summary.impactor_particles
            << " impactor particles, mass ratio " << summary.raw_mass_ratio() << "\n";
  // Lattice points at odd multiples of 1/6 in x, y; the top face layer z = 5 is outside, the bottom one inside.
  CHECK(summary.target_particles == 30u * 30u * 30u);
  CHECK(summary.raw_mass_ratio() == Approx(1.0).epsilon(1e-12));
  CHECK(summary.impactor_particles == 93u);  // lattice points with i^2 + j^2 + k^2 < 9
  const auto& m = store.get<field::Mass>();
  const auto& rho = store.get<field::Density>();
  const auto& alpha = store.get<field::Distension>();
  const auto& material = store.get<field::MaterialId>();
  double impactor_mass = 0;
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    if (material[i] == 1) impactor_mass += m[i];
    if (material[i] == 0) {
      REQUIRE(rho[i] == Approx(2650.0 * 0.8));
      REQUIRE(alpha[i] == Approx(1.25));
    }
  }
  CHECK(impactor_mass == Approx(impactor.mass_kg).epsilon(1e-13));
  // The particle mass ratio, from the built particles: every target particle weighs the same here.
  double target_particle = 0.0, impactor_particle = 0.0;
  for (std::size_t i = 0; i < store.n_owned(); ++i) (material[i] == 0 ? target_particle : impactor_particle) = m[i];
  std::cout << "box lattice: target / impactor particle mass " << summary.target_to_impactor_particle_mass << "\n";
  CHECK(summary.target_to_impactor_particle_mass == Approx(target_particle / impactor_particle).epsilon(1e-12));
  const bool noted = std::any_of(summary.notes.begin(), summary.notes.end(),
                                 [](const std::string& n) { return n.find("times heavier") != std::string::npos; });
  CHECK(noted == (summary.target_to_impactor_particle_mass > 50.0));
}

TEST_CASE("shell candidates: spacing grows by the ratio per shell and cells partition space", "[impact][setup]") {
  ResolutionConfig resolution;
  resolution.spacing_at_impact_m = 0.5;
  resolution.shell_ratio = 1.1;
  resolution.max_spacing_m = 3.0;
  int shells = 0;
  const auto candidates = shell_candidates(Vec3::Zero(), resolution, 40.0, &shells);
  // Candidates come shell by shell with one cell volume per shell: split them into runs and
  // compare each run's cell^(1/3) with Delta_k = min(Delta_0 r^k, max) and its radii with each other.
  double volume = 0;
  for (const auto& c : candidates) volume += c.cell_volume_m3;
  double worst_law = 0, worst_radius_spread = 0;
  double spacing = resolution.spacing_at_impact_m;
  double inner = std::cbrt(3.0 / (4.0 * std::numbers::pi)) * resolution.spacing_at_impact_m;
  int runs = 0;
  for (std::size_t begin = 1; begin < candidates.size(); ++runs) {
    std::size_t end = begin;
    while (end < candidates.size() && candidates[end].cell_volume_m3 == candidates[begin].cell_volume_m3) ++end;
    spacing = std::min(spacing * resolution.shell_ratio, resolution.max_spacing_m);
    worst_law = std::max(worst_law, std::abs(std::cbrt(candidates[begin].cell_volume_m3) / spacing - 1.0));
    for (std::size_t k = begin; k < end; ++k) {
      worst_radius_spread = std::max(worst_radius_spread,
                                     std::abs(candidates[k].position.norm() - candidates[begin].position.norm()) / spacing);
    }
    inner += spacing;
    begin = end;
  }
  const double ball = 4.0 / 3.0 * std::numbers::pi * inner * inner * inner;
  CHECK(runs == shells - 1);
  CHECK(worst_radius_spread < 1e-9);
  // Nearest-neighbour distance relative to the local spacing: no two candidates crowd each other.
  CandidateCloud adaptor{candidates};
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CandidateCloud>, CandidateCloud, 3>;
  Tree tree(3, adaptor);
  tree.buildIndex();
  double worst_crowding = 1e300;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    unsigned found[2];
    double d2[2];
    tree.knnSearch(candidates[i].position.data(), 2, found, d2);
    worst_crowding = std::min(worst_crowding, std::sqrt(d2[1]) / std::cbrt(candidates[i].cell_volume_m3));
  }
  std::cout << "shells: " << shells << " shells, " << candidates.size() << " candidates, spacing-law error "
            << worst_law << ", cell volume sum / ball " << volume / ball << ", closest pair / spacing "
            << worst_crowding << "\n";
  CHECK(volume / ball == Approx(1.0).epsilon(1e-12));
  CHECK(worst_law < 0.05);
  CHECK(worst_crowding > 0.5);
}

TEST_CASE("graded set-up in a sphere: mass against V rho_solid (1 - phi), ids independent of ranks", "[impact][setup]") {
  const double r = 20.0;
  ProblemConfig problem = test::vertical_problem(Vec3(0, 0, r), 0.6, 1.05);
  const ImpactorConfig impactor = test::small_impactor(0.3, Vec3(0, 0, -5000));
  const ImpactSetup setup = make_impact_setup(make_icosphere_mesh(r, 5), problem, impactor);
  const TargetMaterialState target{2650.0, 0.3, 0.0};
  SetupSummary summary;
  const ParticleStore one = build_initial_particles(setup, target, 1.2, 0, 1, &summary);
  const double error = summary.raw_mass_ratio() - 1.0;
  std::cout << "sphere shells: " << summary.target_particles << " target particles from " << summary.target_candidates
            << " candidates in " << summary.shells << " shells, spacing " << summary.min_spacing_m << ".."
            << summary.max_spacing_m << " m, mass / (V rho_s (1-phi)) - 1 = " << error << ", built in "
            << summary.build_seconds << " s\n";
  // Bound: the boundary layer holds ~ area / spacing^2 cells, each cut at random, so the relative
  // error is ~ sqrt(N_surface) * cell / V; 1% is several times that here.
  CHECK(std::abs(error) < 0.01);
  // The same particles, split over 3 ranks.
  std::vector<std::int64_t> ids;
  std::vector<Vec3> positions;
  for (int rank = 0; rank < 3; ++rank) {
    const ParticleStore part = build_initial_particles(setup, target, 1.2, rank, 3);
    for (std::size_t i = 0; i < part.n_owned(); ++i) {
      ids.push_back(part.get<field::GlobalId>()[i]);
      positions.push_back(part.get<field::Position>()[i]);
    }
  }
  REQUIRE(ids.size() == one.n_owned());
  bool same = true;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    same = same && ids[i] == one.get<field::GlobalId>()[i] && positions[i] == one.get<field::Position>()[i];
  }
  CHECK(same);
  // Normalised masses hit V rho (1 - phi) exactly.
  ImpactSetup normalised = setup;
  normalised.problem.resolution.normalise_target_mass = true;
  SetupSummary s2;
  build_initial_particles(normalised, target, 1.2, 0, 1, &s2);
  CHECK(s2.target_mass_kg == Approx(s2.expected_target_mass_kg).epsilon(1e-12));
}

TEST_CASE("bad input is refused with a clear message", "[impact][setup]") {
  const TriangleMesh box = make_box_mesh(Vec3(-5, -5, -5), Vec3(5, 5, 5));
  ProblemConfig problem = test::vertical_problem(Vec3(0.5, 0.5, 7.0), 0.5);
  const ImpactorConfig impactor = test::small_impactor(0.5, Vec3(0, 0, -1000));
  REQUIRE_THROWS_WITH(make_impact_setup(box, problem, impactor), Contains("/impact_point_m") && Contains("is 2 m outside"));

  problem.impact_point_body = Vec3(0.5, 0.5, 5.0);
  ImpactorConfig inside = impactor;
  inside.centre_body_m = Vec3(0, 0, 5.2);
  REQUIRE_THROWS_WITH(make_impact_setup(box, problem, inside), Contains("starts inside the target"));

  ImpactorConfig under = impactor;
  under.allow_under_resolved = false;
  REQUIRE_THROWS_WITH(make_impact_setup(box, problem, under), Contains("1 target particles per impactor radius") &&
                                                                   Contains("allow_under_resolved"));
  under.particles_per_radius = 2;
  REQUIRE_THROWS_WITH(make_impact_setup(box, problem, under), Contains("particles_per_radius"));

  ImpactorConfig away = impactor;
  away.velocity_body_m_s = Vec3(0, 0, 1000);
  REQUIRE_THROWS_WITH(make_impact_setup(box, problem, away), Contains("does not move into the surface"));

  TriangleMesh open = box;
  open.triangles.pop_back();
  REQUIRE_THROWS_WITH(make_impact_setup(open, problem, impactor), Contains("/shape/file") && Contains("open"));

  // Through the JSON reader: a missing shape file, an unknown key, an open mesh file.
  nlohmann::json p = paper_problem(2.0, 1.1);
  p["shape"]["file"] = "configs/shapes/missing.obj";
  REQUIRE_THROWS_WITH(from_json(p, paper_impactor()), Contains("spec.json: /problem/shape/file") && Contains("not found"));
  p = paper_problem(2.0, 1.1);
  p["resolution"]["spacing_m"] = 1;
  REQUIRE_THROWS_WITH(from_json(p, paper_impactor()), Contains("/problem/resolution/spacing_m: unknown key"));
  const std::string open_file = test::temp_file("open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\n");
  p = paper_problem(2.0, 1.1);
  p["shape"]["file"] = open_file;
  REQUIRE_THROWS_WITH(from_json(p, paper_impactor()), Contains("/problem/shape/file") && Contains("3 open"));
  // The paper's impact point lies 7 m off the Gaskell model scaled by volume (see docs/impact.md).
  p = paper_problem(2.0, 1.1);
  p.erase("impact_point_tolerance_m");
  REQUIRE_THROWS_WITH(from_json(p, paper_impactor()), Contains("/problem/impact_point_m") && Contains("is 7.04"));
  nlohmann::json imp = paper_impactor();
  imp["allow_under_resolved"] = false;
  REQUIRE_THROWS_WITH(from_json(paper_problem(2.0, 1.1), imp), Contains("/problem/resolution/spacing_at_impact_m"));
}

TEST_CASE("the paper's set-up: Itokawa at 276,386 m^3, impact point and coarse graded particles", "[impact][setup]") {
  const auto t0 = std::chrono::steady_clock::now();
  const ImpactSetup setup = from_json(paper_problem(0.7, 1.04), paper_impactor());
  const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const ImpactGeometry& g = setup.geometry;
  const TargetMaterialState target{2650.0, 0.18, 0.0};
  SetupSummary summary;
  const ParticleStore store = build_initial_particles(setup, target, 1.2, 0, 1, &summary);
  std::cout << "paper set-up: mesh volume " << g.properties.volume << " m^3, long axis " << g.properties.long_axis()
            << " m, impact point " << g.impact_point_offset_m << " m from the surface, incidence "
            << g.incidence_angle_deg << " deg (paper: mean 9.5), impactor radius " << g.impactor_radius_m
            << " m; shape read + placed in " << setup_s << " s; " << summary.target_particles << " + "
            << summary.impactor_particles << " particles built in " << summary.build_seconds
            << " s; mass / (V rho_s (1 - phi)) = " << summary.raw_mass_ratio() << " (" << summary.target_mass_kg
            << " kg vs paper 6.0e8)\n";
  CHECK(g.properties.volume == Approx(276386.0).epsilon(1e-9));
  CHECK((g.impactor_velocity.normalized() + Vec3::UnitZ()).norm() < 1e-12);
  CHECK(g.impactor_radius_m == Approx(0.378).epsilon(2e-3));
  CHECK(g.orbital_direction.dot(g.impactor_velocity.normalized()) ==
        Approx(Vec3(-12.0, -6314.0, 3511.0).normalized().y()).epsilon(1e-12));
  CHECK(g.surface->distance(g.impact_point) < 1e-9);  // snapped onto the surface
  CHECK(std::abs(summary.raw_mass_ratio() - 1.0) < 0.01);
  CHECK(summary.target_particles > 20000);  // "a few 10^4"
  // How fast the set-up builds is a benchmark figure (bench/setup_bench.sh), not asserted here.
  CHECK(store.n_owned() == summary.target_particles + summary.impactor_particles);
  // A 93-particle impactor in a 0.7 m target: the lightest (finest) target particles against an
  // impactor particle, from the built store, and the set-up's warning above 50:1.
  const auto& m = store.get<field::Mass>();
  const auto& material = store.get<field::MaterialId>();
  double finest_target = 1e300, impactor_particle = 0.0;
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    if (material[i] == 0) finest_target = std::min(finest_target, m[i]);
    if (material[i] == 1) impactor_particle = m[i];
  }
  std::cout << "paper set-up: target / impactor particle mass " << summary.target_to_impactor_particle_mass << "\n";
  CHECK(summary.target_to_impactor_particle_mass == Approx(finest_target / impactor_particle).epsilon(1e-9));
  CHECK(summary.target_to_impactor_particle_mass > 50.0);
  CHECK(std::any_of(summary.notes.begin(), summary.notes.end(),
                    [](const std::string& n) { return n.find("times heavier") != std::string::npos; }));
}
