// "impact": the asteroid impact of the paper, from a shape model. The set-up and the diagnostics are
// solver/impact's; this file wires them into the run loop (materials, initial particles, history row,
// result metrics, crater measurements at the configured times).
#include "run/run_problem.hpp"

#include "deflect/solver/impact/diagnostics.hpp"
#include "deflect/solver/impact/particle_setup.hpp"
#include "deflect/solver/impact/setup.hpp"

#include <filesystem>

namespace deflect::solver::run {

namespace {

namespace fs = std::filesystem;

// Where a relative shape file is looked for: the spec's folder and each folder above it (a spec in
// configs/ names "configs/shapes/..." relative to the repository), then the working directory.
std::vector<std::string> shape_search_dirs(const RunSpec& spec) {
  std::vector<std::string> dirs;
  for (fs::path dir = fs::path(spec.base_dir); !dir.empty(); dir = dir.parent_path()) {
    dirs.push_back(dir.string());
    if (dir == dir.root_path()) break;
  }
  dirs.push_back(fs::current_path().string());
  return dirs;
}

class ImpactProblem final : public RunProblem {
 public:
  ImpactProblem(const RunSpec& spec, MPI_Comm comm) : spec_(spec) {
    MPI_Comm_rank(comm, &rank_);
    MPI_Comm_size(comm, &size_);
    const nlohmann::json& doc = spec.document;
    if (!doc.contains("impactor")) throw ConfigError(spec.path + ": /impactor: expected an object (required section)");
    if (!doc.contains("target")) throw ConfigError(spec.path + ": /target: expected an object (required section)");
    ConfigSection root(doc, spec.path, "");
    impact::ImpactSetup setup =
        impact::impact_setup_from_json(root.section("problem"), root.section("impactor"), shape_search_dirs(spec));

    auto target = root.section("target");
    target.section("material");
    target_state_.specific_energy_J_kg = target.number("specific_energy_J_kg", 0.0, 0.0, 1e12);
    target.finish();
    target_material_json_ = &doc.at("target").at("material");
    impactor_material_json_ = &doc.at("impactor").at("material");

    target_id_ = setup.problem.target_material_id;
    impactor_id_ = setup.impactor.material_id;
    if (!((target_id_ == 0 && impactor_id_ == 1) || (target_id_ == 1 && impactor_id_ == 0)))
      throw ConfigError(spec.path + ": /problem: the target and impactor material ids must be 0 and 1 (got " +
                        std::to_string(target_id_) + " and " + std::to_string(impactor_id_) + ")");
    const auto materials_now = materials();  // reads and checks both material blocks before any work
    const Material& target_material = materials_now[static_cast<std::size_t>(target_id_)];
    target_state_.solid_density_kg_m3 = target_material.eos->reference_density();
    target_state_.porosity = 1.0 - 1.0 / target_material.initial_distension();
    if (!(target_state_.solid_density_kg_m3 > 0.0))
      throw ConfigError(spec.path + ": /target/material/eos: the target EOS needs a reference density");

    initial_ = impact::build_initial_particles(setup, target_state_, spec.numerics.nodes_per_h, rank_, size_, &summary_);
    geometry_json_ = impact::to_json(setup);
    crater_times_s_ = setup.problem.crater.times_s;
    diagnostics_ = std::make_unique<impact::ImpactDiagnostics>(std::move(setup), comm);
    diagnostics_->initialise(initial_);
  }

  std::string name() const override { return "impact"; }

  std::vector<Material> materials() const override {
    std::vector<Material> out(2);
    out[static_cast<std::size_t>(target_id_)] =
        material_from_spec(ConfigSection(*target_material_json_, spec_.path, "/target/material"), spec_);
    out[static_cast<std::size_t>(impactor_id_)] =
        material_from_spec(ConfigSection(*impactor_material_json_, spec_.path, "/impactor/material"), spec_);
    return out;
  }

  ParticleStore initial_particles() const override { return initial_; }

  std::vector<output::HistoryWriter::Column> columns() const override {
    return impact::ImpactDiagnostics::history_columns();
  }

  std::vector<double> sample(const Simulation& simulation) const override {
    return diagnostics_->history_row(diagnostics_->sample(simulation.particles()));
  }

  nlohmann::json final_metrics(const Simulation& simulation) const override {
    return diagnostics_->final_metrics(simulation.particles(), simulation.time());
  }

  std::vector<double> measurement_times_s() const override { return crater_times_s_; }

  nlohmann::json measure(const Simulation& simulation) const override {
    const impact::CraterFit fit = diagnostics_->crater(simulation.particles());
    nlohmann::json crater = {{"time_s", simulation.time()}, {"ok", fit.ok}};
    if (!fit.ok) {
      crater["reason"] = fit.reason;
      return crater;
    }
    crater.update({{"width_x_m", fit.width_x_m},
                   {"width_y_m", fit.width_y_m},
                   {"diameter_m", fit.diameter_m},
                   {"depth_m", fit.depth_m},
                   {"cells", fit.cells},
                   {"rms_residual_m", fit.rms_residual_m}});
    return crater;
  }

  // The classification the history's ejecta mass uses, so a picture shows exactly what ΔV excluded.
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> snapshot_int_fields(
      const ParticleStore& store) const override {
    return {{"ejecta", diagnostics_->ejecta_flags(store)}};
  }

  nlohmann::json setup_summary() const override {
    return {{"particles", impact::to_json(summary_)}, {"geometry", geometry_json_}};
  }

 private:
  const RunSpec& spec_;
  int rank_ = 0, size_ = 1;
  int target_id_ = 0, impactor_id_ = 1;
  const nlohmann::json* target_material_json_ = nullptr;
  const nlohmann::json* impactor_material_json_ = nullptr;
  impact::TargetMaterialState target_state_;
  impact::SetupSummary summary_;
  ParticleStore initial_;
  nlohmann::json geometry_json_;
  std::vector<double> crater_times_s_;
  std::unique_ptr<impact::ImpactDiagnostics> diagnostics_;
};

}  // namespace

std::unique_ptr<RunProblem> make_impact_problem(const RunSpec& spec, MPI_Comm comm) {
  return std::make_unique<ImpactProblem>(spec, comm);
}

}  // namespace deflect::solver::run
