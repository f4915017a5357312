// "sphere_collision": a small sphere hitting a larger one at rest, both cut from a cubic lattice. It is
// the run machinery's own test problem (history, checkpoints, restart, rank counts, signals): cheap,
// deterministic and independent of any shape file. Its diagnostics are the momentum bookkeeping of the
// target body only (no ejecta rule, no crater): ΔV = (p_target · ô) / M_target with the target at rest
// initially, and beta = M_target ΔV / (m_impactor v_impactor · ô), the momentum multiplication factor.
#include "run/run_problem.hpp"

#include <cmath>

namespace deflect::solver::run {

namespace {

struct Sphere {
  Vec3 centre = Vec3::Zero();  // [m]
  double radius_m = 0.0;
  Vec3 velocity = Vec3::Zero();  // [m/s]
  double density_kg_m3 = 0.0;
  double specific_energy_J_kg = 0.0;
  int material = 0;
};

class SphereCollision final : public RunProblem {
 public:
  SphereCollision(const RunSpec& spec, MPI_Comm comm) : spec_(spec) {
    MPI_Comm_rank(comm, &rank_);
    MPI_Comm_size(comm, &size_);
    const nlohmann::json& doc = spec.document;
    ConfigSection root(doc, spec.path, "");
    auto problem = root.section("problem");
    problem.choice("type", "sphere_collision", {"sphere_collision"});
    spacing_m_ = problem.number("spacing_m", 1e-6, 1e6, false);
    target_.radius_m = problem.number("target_radius_m", 1e-6, 1e6, false);
    const auto o = problem.vector3("orbital_direction", {0.0, 0.0, -1.0});
    orbital_direction_ = Vec3(o[0], o[1], o[2]);
    if (orbital_direction_.norm() <= 0.0) problem.fail("orbital_direction", "a non-zero vector");
    orbital_direction_.normalize();
    problem.finish();

    auto target = root.section("target");
    auto target_material = target.section("material");
    target_material_json_ = &doc.at("target").at("material");
    target_.density_kg_m3 = target.number("density_kg_m3", 1e-6, 1e6, false);
    target_.specific_energy_J_kg = target.number("specific_energy_J_kg", 0.0, 0.0, 1e12);
    target.finish();
    (void)target_material;

    auto impactor = root.section("impactor");
    impactor.section("material");
    impactor_material_json_ = &doc.at("impactor").at("material");
    impactor_.radius_m = impactor.number("radius_m", 1e-6, 1e6, false);
    impactor_.density_kg_m3 = impactor.number("density_kg_m3", 1e-6, 1e6, false);
    impactor_.specific_energy_J_kg = impactor.number("specific_energy_J_kg", 0.0, 0.0, 1e12);
    const auto v = impactor.vector3("velocity_m_s", {0.0, 0.0, -1000.0});
    impactor_.velocity = Vec3(v[0], v[1], v[2]);
    const double gap_m = impactor.number("gap_m", spacing_m_, 0.0, 1e6);
    impactor.finish();
    check_body_speed(impactor, "velocity_m_s", impactor_.velocity.norm());
    impactor_.material = 1;
    // The impactor starts above the target, on the side it comes from.
    impactor_.centre = -impactor_.velocity.normalized() * (target_.radius_m + impactor_.radius_m + gap_m);
    materials();  // reads and checks both material blocks now, so errors come before any work

    target_count_ = lattice_count(target_);
    impactor_count_ = lattice_count(impactor_);
    if (target_count_ == 0 || impactor_count_ == 0)
      problem.fail("spacing_m", "a spacing small enough to put particles in both spheres");
    const double cell_m3 = spacing_m_ * spacing_m_ * spacing_m_;
    target_mass_kg_ = static_cast<double>(target_count_) * cell_m3 * target_.density_kg_m3;
    impactor_mass_kg_ = static_cast<double>(impactor_count_) * cell_m3 * impactor_.density_kg_m3;
  }

  std::string name() const override { return "sphere_collision"; }

  std::vector<Material> materials() const override {
    std::vector<Material> out;
    out.push_back(material_from_spec(ConfigSection(*target_material_json_, spec_.path, "/target/material"), spec_));
    out.push_back(
        material_from_spec(ConfigSection(*impactor_material_json_, spec_.path, "/impactor/material"), spec_));
    return out;
  }

  ParticleStore initial_particles() const override {
    ParticleStore store;
    std::int64_t id = 0;
    for (const Sphere* sphere : {&target_, &impactor_}) {
      for_each_lattice_point(*sphere, [&](const Vec3& position) {
        if (id % size_ == rank_) append(store, id, position, *sphere);
        ++id;
      });
    }
    return store;
  }

  std::vector<output::HistoryWriter::Column> columns() const override {
    return {{"delta_v", "m/s"}, {"beta", "1"}, {"asteroid_mass", "kg"}, {"total_energy", "J"},
            {"total_momentum_o", "kg m/s"}};
  }

  std::vector<double> sample(const Simulation& simulation) const override {
    const auto [target_mass, target_momentum_o] = target_momentum(simulation);
    const auto totals = simulation.totals();
    const double delta_v = target_momentum_o / target_mass;
    return {delta_v, beta(target_mass, delta_v), target_mass, totals.total_energy(),
            totals.momentum.dot(orbital_direction_)};
  }

  nlohmann::json final_metrics(const Simulation& simulation) const override {
    const auto [target_mass, target_momentum_o] = target_momentum(simulation);
    const double delta_v = target_momentum_o / target_mass;
    return {{"delta_v_m_s", delta_v},
            {"beta", beta(target_mass, delta_v)},
            {"asteroid_mass_kg", target_mass},
            {"initial_asteroid_mass_kg", target_mass_kg_},
            {"ejecta_mass_kg", nullptr},
            {"damaged_mass_fraction", nullptr},
            {"crater_width_x_m", nullptr},
            {"crater_width_y_m", nullptr},
            {"crater_depth_m", nullptr},
            {"simulated_time_s", simulation.time()}};
  }

  nlohmann::json setup_summary() const override {
    return {{"target_particles", target_count_},
            {"impactor_particles", impactor_count_},
            {"target_mass_kg", target_mass_kg_},
            {"impactor_mass_kg", impactor_mass_kg_}};
  }

 private:
  template <class Visit>
  void for_each_lattice_point(const Sphere& sphere, Visit&& visit) const {
    const long half = static_cast<long>(std::ceil(sphere.radius_m / spacing_m_));
    for (long i = -half; i < half; ++i)
      for (long j = -half; j < half; ++j)
        for (long k = -half; k < half; ++k) {
          const Vec3 offset = (Vec3(double(i), double(j), double(k)) + Vec3::Constant(0.5)) * spacing_m_;
          if (offset.norm() <= sphere.radius_m) visit(sphere.centre + offset);
        }
  }

  std::int64_t lattice_count(const Sphere& sphere) const {
    std::int64_t count = 0;
    for_each_lattice_point(sphere, [&](const Vec3&) { ++count; });
    return count;
  }

  void append(ParticleStore& store, std::int64_t id, const Vec3& position, const Sphere& sphere) const {
    const std::size_t i = store.n_owned();
    store.resize_owned(i + 1);
    store.get<field::Position>()[i] = position;
    store.get<field::Velocity>()[i] = sphere.velocity;
    store.get<field::Mass>()[i] = sphere.density_kg_m3 * spacing_m_ * spacing_m_ * spacing_m_;
    store.get<field::Density>()[i] = sphere.density_kg_m3;
    store.get<field::SpecificEnergy>()[i] = sphere.specific_energy_J_kg;
    store.get<field::SmoothingLength>()[i] = spec_.numerics.nodes_per_h * spacing_m_;
    store.get<field::MaterialId>()[i] = sphere.material;
    store.get<field::GlobalId>()[i] = id;
    store.get<field::Distension>()[i] = 1.0;
  }

  // (mass, momentum along ô) of the target material. Collective.
  std::pair<double, double> target_momentum(const Simulation& simulation) const {
    const auto& store = simulation.particles();
    const auto& m = store.get<field::Mass>();
    const auto& v = store.get<field::Velocity>();
    const auto& material = store.get<field::MaterialId>();
    std::vector<double> local(2, 0.0);
    for (std::size_t i = 0; i < store.n_owned(); ++i) {
      if (material[i] != target_.material) continue;
      local[0] += m[i];
      local[1] += m[i] * v[i].dot(orbital_direction_);
    }
    const auto global = simulation.domain().sum(local);
    return {global[0], global[1]};
  }

  double beta(double target_mass, double delta_v) const {
    const double impactor_momentum_o = impactor_mass_kg_ * impactor_.velocity.dot(orbital_direction_);
    return impactor_momentum_o != 0.0 ? target_mass * delta_v / impactor_momentum_o : 0.0;
  }

  const RunSpec& spec_;
  int rank_ = 0, size_ = 1;
  double spacing_m_ = 0.0;
  Sphere target_, impactor_;
  Vec3 orbital_direction_ = Vec3::UnitZ();
  const nlohmann::json* target_material_json_ = nullptr;
  const nlohmann::json* impactor_material_json_ = nullptr;
  std::int64_t target_count_ = 0, impactor_count_ = 0;
  double target_mass_kg_ = 0.0, impactor_mass_kg_ = 0.0;
};

}  // namespace

std::unique_ptr<RunProblem> make_sphere_collision(const RunSpec& spec, MPI_Comm comm) {
  return std::make_unique<SphereCollision>(spec, comm);
}

std::unique_ptr<RunProblem> make_run_problem(const RunSpec& spec, MPI_Comm comm) {
  const auto& problem = spec.document.at("problem");
  const std::string type = problem.is_object() ? problem.value("type", std::string("impact")) : "impact";
  if (type == "sphere_collision") return make_sphere_collision(spec, comm);
  if (type == "impact") return make_impact_problem(spec, comm);
  if (type == "sphere_plate") return make_sphere_plate(spec, comm);
  throw ConfigError(spec.path + ": /problem/type: expected \"impact\", \"sphere_collision\" or \"sphere_plate\", got \"" +
                    type + "\"");
}

}  // namespace deflect::solver::run
