// "sphere_plate": a sphere fired into a box-shaped plate, both cut from ONE simple-cubic lattice of
// spacing dx with its points at origin + (i, j, k) dx. It is the geometry of LAMMPS MACHDYN's impact3d
// example (`lattice sc dx` + `create_atoms` in a sphere and a block region; bench/peers/), so deflect
// runs exactly the peer's particle set side by side with it (36,974 particles at dx = 0.5 mm).
//
// A lattice point belongs to a body when it lies inside it or on its surface (LAMMPS's regions test
// r <= radius and lo <= x <= hi); a point within 1e-9 dx of a surface counts as on it, so points that
// lie on the surface in exact arithmetic are kept whatever the round-off.
//
// Diagnostics follow sphere_collision with the plate as the "target": ô is the impact direction (the
// projectile's velocity, normalised), ΔV = (p_plate · ô) / M_plate (the plate starts at rest), and
// beta = (p_plate · ô) / (m_proj v_proj · ô), the fraction of the projectile's momentum the plate holds.
#include "run/run_problem.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace deflect::solver::run {

namespace {

/// A body's material and initial state; the geometry is a sphere or an axis-aligned box.
struct Body {
  double density_kg_m3 = 0.0;
  double distension = 1.0;  // [1] alpha0 of a porous material
  double specific_energy_J_kg = 0.0;
  Vec3 velocity = Vec3::Zero();  // [m/s]
  int material = 0;
};

constexpr int plate_material = 0;
constexpr int projectile_material = 1;

Vec3 to_vec3(const std::vector<double>& v) { return Vec3(v[0], v[1], v[2]); }

std::vector<double> required_vector3(ConfigSection& section, const std::string& key) {
  if (!section.has(key)) section.fail(key, "an array of 3 numbers (required)");
  return section.vector3(key, {});
}

class SpherePlate final : public RunProblem {
 public:
  SpherePlate(const RunSpec& spec, MPI_Comm comm) : spec_(spec) {
    MPI_Comm_rank(comm, &rank_);
    MPI_Comm_size(comm, &size_);
    const nlohmann::json& doc = spec.document;
    ConfigSection root(doc, spec.path, "");

    auto problem = root.section("problem");
    problem.choice("type", "sphere_plate", {"sphere_plate"});
    spacing_m_ = problem.number("spacing_m", 1e-9, 1e6, false);
    origin_ = to_vec3(problem.vector3("lattice_origin_m", {0.0, 0.0, 0.0}));
    problem.finish();

    auto target = root.section("target");
    if (!target.has("material")) target.fail("material", "a material object (required)");
    target.section("material");
    plate_material_json_ = &doc.at("target").at("material");
    lower_ = to_vec3(required_vector3(target, "lower_corner_m"));
    upper_ = to_vec3(required_vector3(target, "upper_corner_m"));
    if ((upper_ - lower_).minCoeff() <= 0.0) target.fail("upper_corner_m", "every component > lower_corner_m");
    plate_.density_kg_m3 = target.number("density_kg_m3", 0.0, 0.0, 1e6, false);  // 0: the material's density
    plate_.specific_energy_J_kg = target.number("specific_energy_J_kg", 0.0, 0.0, 1e12);
    target.finish();
    plate_.material = plate_material;

    auto impactor = root.section("impactor");
    if (!impactor.has("material")) impactor.fail("material", "a material object (required)");
    impactor.section("material");
    projectile_material_json_ = &doc.at("impactor").at("material");
    centre_ = to_vec3(required_vector3(impactor, "centre_m"));
    radius_m_ = impactor.number("radius_m", 1e-9, 1e6, false);
    projectile_.velocity = to_vec3(required_vector3(impactor, "velocity_m_s"));
    check_body_speed(impactor, "velocity_m_s", projectile_.velocity.norm());
    projectile_.density_kg_m3 = impactor.number("density_kg_m3", 0.0, 0.0, 1e6, false);
    projectile_.specific_energy_J_kg = impactor.number("specific_energy_J_kg", 0.0, 0.0, 1e12);
    impactor.finish();
    projectile_.material = projectile_material;
    direction_ = projectile_.velocity.normalized();

    // Reads and checks both material blocks now, so their errors come before any work; a body
    // without its own density takes its material's unstressed bulk density.
    const auto built = materials();
    for (Body* body : {&plate_, &projectile_}) {
      const Material& material = built[static_cast<std::size_t>(body->material)];
      body->distension = material.initial_distension();
      if (body->density_kg_m3 <= 0.0) body->density_kg_m3 = material.initial_density();
    }
    if (plate_.density_kg_m3 <= 0.0)
      target.fail("density_kg_m3", "a density > 0 (the material's EOS has no reference density)");
    if (projectile_.density_kg_m3 <= 0.0)
      impactor.fail("density_kg_m3", "a density > 0 (the material's EOS has no reference density)");

    // A spacing far below the bodies' size would loop for ever here: refuse it first.
    constexpr double max_lattice_points = 1e9;  // [1] per body's bounding box
    if (box_points(plate_lower_index(), plate_upper_index()) > max_lattice_points ||
        box_points(sphere_lower_index(), sphere_upper_index()) > max_lattice_points)
      problem.fail("spacing_m", "a spacing that puts at most 1e9 lattice points in each body's bounding box");

    std::int64_t overlap = 0;
    for_each_lattice_point(plate_lower_index(), plate_upper_index(), [&](const Vec3& x) {
      ++plate_count_;
      overlap += in_sphere(x);
    });
    for_each_lattice_point(sphere_lower_index(), sphere_upper_index(), [&](const Vec3& x) {
      projectile_count_ += in_sphere(x);
    });
    if (overlap > 0)
      impactor.fail("centre_m", "a sphere that shares no lattice point with the plate (" + std::to_string(overlap) +
                                    " shared)");
    if (projectile_count_ == 0) problem.fail("spacing_m", "a spacing small enough to put particles in the sphere");
    if (plate_count_ == 0) problem.fail("spacing_m", "a spacing small enough to put particles in the plate");
    const double cell_m3 = spacing_m_ * spacing_m_ * spacing_m_;
    plate_mass_kg_ = static_cast<double>(plate_count_) * cell_m3 * plate_.density_kg_m3;
    projectile_mass_kg_ = static_cast<double>(projectile_count_) * cell_m3 * projectile_.density_kg_m3;
  }

  std::string name() const override { return "sphere_plate"; }

  std::vector<Material> materials() const override {
    std::vector<Material> out;
    out.push_back(material_from_spec(ConfigSection(*plate_material_json_, spec_.path, "/target/material"), spec_));
    out.push_back(
        material_from_spec(ConfigSection(*projectile_material_json_, spec_.path, "/impactor/material"), spec_));
    return out;
  }

  // Ids: the sphere's points first, then the plate's (the order of LAMMPS's two create_atoms), each in
  // lattice order; the same on any rank count.
  ParticleStore initial_particles() const override {
    ParticleStore store;
    std::int64_t id = 0;
    for_each_lattice_point(sphere_lower_index(), sphere_upper_index(), [&](const Vec3& x) {
      if (!in_sphere(x)) return;
      if (id % size_ == rank_) append(store, id, x, projectile_);
      ++id;
    });
    for_each_lattice_point(plate_lower_index(), plate_upper_index(), [&](const Vec3& x) {
      if (id % size_ == rank_) append(store, id, x, plate_);
      ++id;
    });
    return store;
  }

  std::vector<output::HistoryWriter::Column> columns() const override {
    return {{"delta_v", "m/s"},
            {"beta", "1"},
            {"projectile_velocity", "m/s"},
            {"plate_velocity", "m/s"},
            {"projectile_momentum", "kg m/s"},
            {"plate_momentum", "kg m/s"},
            {"total_momentum_o", "kg m/s"},
            {"momentum_x", "kg m/s"},
            {"momentum_y", "kg m/s"},
            {"momentum_z", "kg m/s"},
            {"total_energy", "J"},
            {"kinetic_energy", "J"},
            {"internal_energy", "J"},
            {"projectile_front", "m"},
            {"plate_rear", "m"},
            {"mean_neighbours", "1"},
            {"pair_rebuilds", "1"}};
  }

  std::vector<double> sample(const Simulation& simulation) const override {
    const State s = state(simulation);
    return {s.plate_velocity(),
            beta(s),
            s.projectile_velocity(),
            s.plate_velocity(),
            s.projectile_momentum_o,
            s.plate_momentum_o,
            s.totals.momentum.dot(direction_),
            s.totals.momentum.x(),
            s.totals.momentum.y(),
            s.totals.momentum.z(),
            s.totals.total_energy(),
            s.totals.kinetic_energy,
            s.totals.internal_energy,
            s.projectile_front_m,
            s.plate_rear_m,
            s.mean_neighbours,
            s.pair_rebuilds};
  }

  nlohmann::json final_metrics(const Simulation& simulation) const override {
    const State s = state(simulation);
    return {{"delta_v_m_s", s.plate_velocity()},
            {"beta", beta(s)},
            {"asteroid_mass_kg", s.plate_mass_kg},
            {"initial_asteroid_mass_kg", plate_mass_kg_},
            {"ejecta_mass_kg", nullptr},
            {"damaged_mass_fraction", nullptr},
            {"crater_width_x_m", nullptr},
            {"crater_width_y_m", nullptr},
            {"crater_depth_m", nullptr},
            {"crater_diameter_m", nullptr},
            {"simulated_time_s", simulation.time()},
            {"projectile_velocity_m_s", s.projectile_velocity()},
            {"plate_velocity_m_s", s.plate_velocity()},
            {"projectile_momentum_kg_m_s", s.projectile_momentum_o},
            {"plate_momentum_kg_m_s", s.plate_momentum_o},
            {"total_energy_J", s.totals.total_energy()},
            {"mean_neighbours", s.mean_neighbours},
            {"derivative_evaluations_per_step", simulation.statistics().derivative_evaluations},
            {"pair_rebuilds", s.pair_rebuilds}};
  }

  nlohmann::json setup_summary() const override {
    return {{"particles",
             {{"total", projectile_count_ + plate_count_},
              {"projectile", projectile_count_},
              {"plate", plate_count_},
              {"projectile_mass_kg", projectile_mass_kg_},
              {"plate_mass_kg", plate_mass_kg_},
              {"notes", "sphere and plate cut from one simple-cubic lattice (points on a surface included)"}}},
            {"geometry",
             {{"spacing_m", spacing_m_},
              {"lattice_origin_m", {origin_.x(), origin_.y(), origin_.z()}},
              {"impact_direction", {direction_.x(), direction_.y(), direction_.z()}},
              {"initial_projectile_momentum_kg_m_s", projectile_mass_kg_ * projectile_.velocity.dot(direction_)}}}};
  }

 private:
  using Index3 = std::array<long, 3>;

  // Round-off allowance [m] for "on the surface".
  double tolerance_m() const { return 1e-9 * spacing_m_; }

  Index3 lower_index(const Vec3& corner) const {
    Index3 out{};
    for (int a = 0; a < 3; ++a)
      out[a] = static_cast<long>(std::ceil((corner[a] - origin_[a] - tolerance_m()) / spacing_m_));
    return out;
  }
  Index3 upper_index(const Vec3& corner) const {
    Index3 out{};
    for (int a = 0; a < 3; ++a)
      out[a] = static_cast<long>(std::floor((corner[a] - origin_[a] + tolerance_m()) / spacing_m_));
    return out;
  }
  Index3 plate_lower_index() const { return lower_index(lower_); }
  Index3 plate_upper_index() const { return upper_index(upper_); }
  Index3 sphere_lower_index() const { return lower_index(centre_ - Vec3::Constant(radius_m_)); }
  Index3 sphere_upper_index() const { return upper_index(centre_ + Vec3::Constant(radius_m_)); }

  static double box_points(const Index3& lo, const Index3& hi) {
    double count = 1.0;
    for (int a = 0; a < 3; ++a) count *= static_cast<double>(std::max(0L, hi[a] - lo[a] + 1));
    return count;
  }

  bool in_sphere(const Vec3& x) const { return (x - centre_).norm() <= radius_m_ + tolerance_m(); }

  // Visits origin + (i, j, k) dx for every index in [lo, hi] (inclusive), i slowest.
  template <class Visit>
  void for_each_lattice_point(const Index3& lo, const Index3& hi, Visit&& visit) const {
    for (long i = lo[0]; i <= hi[0]; ++i)
      for (long j = lo[1]; j <= hi[1]; ++j)
        for (long k = lo[2]; k <= hi[2]; ++k)
          visit(Vec3(origin_.x() + static_cast<double>(i) * spacing_m_, origin_.y() + static_cast<double>(j) * spacing_m_,
                     origin_.z() + static_cast<double>(k) * spacing_m_));
  }

  void append(ParticleStore& store, std::int64_t id, const Vec3& position, const Body& body) const {
    const std::size_t i = store.n_owned();
    store.resize_owned(i + 1);
    store.get<field::Position>()[i] = position;
    store.get<field::Velocity>()[i] = body.velocity;
    store.get<field::Mass>()[i] = body.density_kg_m3 * spacing_m_ * spacing_m_ * spacing_m_;
    store.get<field::Density>()[i] = body.density_kg_m3;
    store.get<field::SpecificEnergy>()[i] = body.specific_energy_J_kg;
    store.get<field::SmoothingLength>()[i] = spec_.numerics.nodes_per_h * spacing_m_;
    store.get<field::MaterialId>()[i] = body.material;
    store.get<field::GlobalId>()[i] = id;
    store.get<field::Distension>()[i] = body.distension;
  }

  struct State {
    double projectile_mass_kg = 0.0, plate_mass_kg = 0.0;
    double projectile_momentum_o = 0.0, plate_momentum_o = 0.0;  // [kg m/s] along ô
    double projectile_front_m = 0.0, plate_rear_m = 0.0;         // [m] largest x · ô of each body
    double mean_neighbours = 0.0;                                // [1] neighbours per particle
    double pair_rebuilds = 0.0;  // [1] pair list + halo rebuilds since the (segment's) start
    ConservedTotals totals;
    double projectile_velocity() const { return projectile_mass_kg > 0.0 ? projectile_momentum_o / projectile_mass_kg : 0.0; }
    double plate_velocity() const { return plate_mass_kg > 0.0 ? plate_momentum_o / plate_mass_kg : 0.0; }
  };

  // Collective: every rank returns the same state.
  State state(const Simulation& simulation) const {
    const auto& store = simulation.particles();
    const auto& m = store.get<field::Mass>();
    const auto& x = store.get<field::Position>();
    const auto& v = store.get<field::Velocity>();
    const auto& material = store.get<field::MaterialId>();
    constexpr double lowest = -std::numeric_limits<double>::max();
    std::vector<double> local(5, 0.0);  // m_proj, p_proj, m_plate, p_plate, neighbour links
    double projectile_front = lowest, plate_rear = lowest;
    for (std::size_t i = 0; i < store.n_owned(); ++i) {
      const bool projectile = material[i] == projectile_material;
      const double along = x[i].dot(direction_);
      local[projectile ? 0 : 2] += m[i];
      local[projectile ? 1 : 3] += m[i] * v[i].dot(direction_);
      double& front = projectile ? projectile_front : plate_rear;
      front = std::max(front, along);
    }
    local[4] = static_cast<double>(simulation.statistics().owned_neighbour_links);
    const auto global = simulation.domain().sum(local);
    State s;
    s.projectile_mass_kg = global[0];
    s.projectile_momentum_o = global[1];
    s.plate_mass_kg = global[2];
    s.plate_momentum_o = global[3];
    const double particles = static_cast<double>(projectile_count_ + plate_count_);
    s.mean_neighbours = global[4] / particles;
    s.projectile_front_m = simulation.domain().max(projectile_front);
    s.plate_rear_m = simulation.domain().max(plate_rear);
    s.pair_rebuilds = simulation.domain().max(static_cast<double>(simulation.statistics().pair_rebuilds));
    s.totals = simulation.totals();
    return s;
  }

  double beta(const State& s) const {
    const double initial = projectile_mass_kg_ * projectile_.velocity.dot(direction_);
    return initial != 0.0 ? s.plate_momentum_o / initial : 0.0;
  }

  const RunSpec& spec_;
  int rank_ = 0, size_ = 1;
  double spacing_m_ = 0.0;
  Vec3 origin_ = Vec3::Zero();                          // [m] a lattice point
  Vec3 lower_ = Vec3::Zero(), upper_ = Vec3::Zero();    // [m] plate corners
  Vec3 centre_ = Vec3::Zero();                          // [m] sphere centre
  double radius_m_ = 0.0;
  Vec3 direction_ = Vec3::UnitX();                      // ô, the impact direction
  Body plate_, projectile_;
  const nlohmann::json* plate_material_json_ = nullptr;
  const nlohmann::json* projectile_material_json_ = nullptr;
  std::int64_t projectile_count_ = 0, plate_count_ = 0;
  double projectile_mass_kg_ = 0.0, plate_mass_kg_ = 0.0;
};

}  // namespace

std::unique_ptr<RunProblem> make_sphere_plate(const RunSpec& spec, MPI_Comm comm) {
  return std::make_unique<SpherePlate>(spec, comm);
}

}  // namespace deflect::solver::run
