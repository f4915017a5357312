#include "problem.hpp"

#if __has_include("deflect/solver/output.hpp")
#include "deflect/solver/output.hpp"
#define DEFLECT_HAVE_OUTPUT 1
#endif
#include "deflect/version.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace deflect::solver {

std::vector<std::string> verification_problems() { return {"sod", "sedov", "noh", "elastic_wave", "plastic_yield", "compaction", "spall", "rings"}; }

nlohmann::json run_verification(const std::string& problem, const VerifyOptions& options, MPI_Comm comm) {
  verify::ProblemContext context{comm, 0, 1, options, {}};
  MPI_Comm_rank(comm, &context.rank);
  MPI_Comm_size(comm, &context.size);
  if (problem == "sod") return verify::run_sod(context);
  if (problem == "sedov") return verify::run_sedov(context);
  if (problem == "noh") return verify::run_noh(context);
  if (problem == "elastic_wave") return verify::run_elastic_wave(context);
  if (problem == "plastic_yield") return verify::run_plastic_yield(context);
  if (problem == "compaction") return verify::run_compaction(context);
  if (problem == "spall") return verify::run_spall(context);
  if (problem == "rings") return verify::run_rings(context);
  std::string known;
  for (const auto& name : verification_problems()) known += (known.empty() ? "" : ", ") + name;
  throw ConfigError("unknown verification problem '" + problem + "' (expected one of " + known + ")");
}

namespace verify {

nlohmann::json resolve_config(const nlohmann::json& defaults, const VerifyOptions& options) {
  nlohmann::json config = defaults;
  if (!options.config_path.empty()) {
    const auto file = read_json_file(options.config_path);
    if (!file.is_object()) throw ConfigError(options.config_path + ": /: expected a JSON object");
    config.merge_patch(file);
  }
  if (options.resolution > 0) config["resolution"] = options.resolution;
  return config;
}

void add_owned_share(ParticleStore& store, std::int64_t id, const ParticleSeed& seed, int rank, int size) {
  if (id % size != rank) return;
  const std::size_t i = store.n_owned();
  store.resize_owned(i + 1);
  store.get<field::Position>()[i] = seed.position;
  store.get<field::Velocity>()[i] = seed.velocity;
  store.get<field::Mass>()[i] = seed.mass;
  store.get<field::Density>()[i] = seed.density;
  store.get<field::SpecificEnergy>()[i] = seed.specific_energy;
  store.get<field::SmoothingLength>()[i] = seed.smoothing_length;
  store.get<field::MaterialId>()[i] = seed.material;
  store.get<field::GlobalId>()[i] = id;
  store.get<field::Distension>()[i] = 1.0;
}

namespace {

void write_snapshot_if_asked(const Simulation& simulation, const ProblemContext& context, const std::string& name) {
  if (context.options.output_dir.empty()) return;
#ifndef DEFLECT_HAVE_OUTPUT
  (void)simulation;
  (void)name;
  throw ConfigError("--out: snapshot output is not built into this deflect");
#else
  if (context.rank == 0) std::filesystem::create_directories(context.options.output_dir);
  MPI_Barrier(context.comm);
  const auto& store = simulation.particles();
  const std::size_t n = store.n_owned();
  auto flat = [n](const std::vector<Vec3>& v) {
    std::vector<double> out(3 * n);
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) out[3 * i + a] = v[i][a];
    return out;
  };
  const auto position = flat(store.get<field::Position>());
  const auto velocity = flat(store.get<field::Velocity>());
  std::vector<output::FieldView> fields{
      {"position", "m", 3, position},
      {"velocity", "m/s", 3, velocity},
      {"mass", "kg", 1, std::span<const double>(store.get<field::Mass>().data(), n)},
      {"density", "kg/m^3", 1, std::span<const double>(store.get<field::Density>().data(), n)},
      {"pressure", "Pa", 1, std::span<const double>(store.get<field::Pressure>().data(), n)},
      {"specific_internal_energy", "J/kg", 1, std::span<const double>(store.get<field::SpecificEnergy>().data(), n)},
      {"smoothing_length", "m", 1, std::span<const double>(store.get<field::SmoothingLength>().data(), n)},
  };
  // Solid problems also compare their damage, distension and deviatoric stress across rank counts.
  std::vector<double> deviatoric(6 * n);
  if (simulation.has_solids()) {
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < 6; ++c) deviatoric[6 * i + c] = store.get<field::DeviatoricStress>()[i][c];
    fields.push_back({"damage", "1", 1, std::span<const double>(store.get<field::Damage>().data(), n)});
    fields.push_back({"distension", "1", 1, std::span<const double>(store.get<field::Distension>().data(), n)});
    fields.push_back({"deviatoric_stress", "Pa", 6, deviatoric});
  }
  std::vector<std::int64_t> material(store.get<field::MaterialId>().begin(),
                                     store.get<field::MaterialId>().begin() + static_cast<std::ptrdiff_t>(n));
  std::vector<output::IntFieldView> int_fields{{"material_id", material}};
  output::RunMetadata metadata{context.config, version_string, git_revision, context.config.value("problem", "")};
  output::write_snapshot(context.options.output_dir + "/" + name + ".h5", context.comm, simulation.time(),
                         simulation.step_count(),
                         std::span<const std::int64_t>(store.get<field::GlobalId>().data(), n), fields, int_fields,
                         metadata);
#endif
}

}  // namespace

void run_and_measure(Simulation& simulation, double t_end, const ProblemContext& context, nlohmann::json& metrics,
                     const std::function<void(const Simulation&)>& observer) {
  simulation.initialise();
  write_snapshot_if_asked(simulation, context, "initial");
  const auto before = simulation.totals();
  // Momentum drift is measured against sum m|v|, the scale of momentum that can cancel.
  auto momentum_magnitude_sum = [&simulation] {
    const auto& store = simulation.particles();
    double local = 0;
    for (std::size_t i = 0; i < store.n_owned(); ++i)
      local += store.get<field::Mass>()[i] * store.get<field::Velocity>()[i].norm();
    return simulation.domain().sum(local);
  };
  const double momentum_scale_start = momentum_magnitude_sum();
  const bool progress = context.options.progress && context.rank == 0 && isatty(STDERR_FILENO);
  const auto start = std::chrono::steady_clock::now();
  std::size_t pair_sum = 0, evaluated_sum = 0;
  long particle_steps = 0;
  const auto n_total = simulation.domain().sum(static_cast<std::int64_t>(simulation.particles().n_owned()));
  simulation.advance_to(t_end, [&](const Simulation& s) {
    if (observer) observer(s);
    pair_sum += s.statistics().owned_neighbour_links;
    evaluated_sum += s.statistics().pairs;
    particle_steps += n_total;
    if (progress && s.step_count() % 10 == 0) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double eta = elapsed / s.time() * (t_end - s.time());
      std::fprintf(stderr, "\r  t = %.4g / %.4g  dt = %.3g  step %ld  %.1f steps/s  ETA %.0f s   ", s.time(), t_end,
                   s.dt(), s.step_count(), s.step_count() / std::max(elapsed, 1e-9), eta);
    }
  });
  if (progress) std::fprintf(stderr, "\n");
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_snapshot_if_asked(simulation, context, "final");
  const auto after = simulation.totals();
  const double momentum_scale = std::max(momentum_scale_start, momentum_magnitude_sum());
  const double total_pairs = simulation.domain().sum(static_cast<double>(pair_sum));
  const long steps = simulation.step_count();
  metrics["particles"] = n_total;
  metrics["ranks"] = context.size;
  metrics["steps"] = steps;
  metrics["pair_rebuilds"] = simulation.statistics().pair_rebuilds;
  metrics["t_end_s"] = simulation.time();
  metrics["wall_seconds"] = wall;
  metrics["derivative_evaluations_per_step"] = 1;
  metrics["mean_neighbours"] = steps > 0 ? total_pairs / (static_cast<double>(steps) * n_total) : 0.0;
  // The pair evaluations of a step's sweep over all ranks, and the ghosts the ranks hold: the work
  // and the halo that a decomposition adds (a pair across ranks counts twice unless evaluated once).
  const double evaluated = simulation.domain().sum(static_cast<double>(evaluated_sum));
  metrics["pairs_evaluated_per_step"] = steps > 0 ? evaluated / static_cast<double>(steps) : 0.0;
  metrics["ghosts"] = simulation.domain().sum(static_cast<std::int64_t>(simulation.statistics().ghosts));
  // With time bins a step updates only its active particles: count those.
  const double updates = simulation.domain().sum(static_cast<double>(simulation.statistics().total_particle_updates));
  if (simulation.numerics().time_bins.max_bins > 0) {
    metrics["particle_updates"] = updates;
    metrics["substeps"] = simulation.statistics().total_substeps;
    // The busiest rank's share of the updates against an even split (1 = perfectly balanced work).
    const double mine = static_cast<double>(simulation.statistics().total_particle_updates);
    metrics["rank_work_imbalance"] = updates > 0 ? simulation.domain().max(mine) * context.size / updates : 1.0;
    metrics["woken_particles"] = simulation.domain().sum(static_cast<double>(simulation.statistics().woken));
    metrics["bins_over_cfl"] = simulation.domain().sum(static_cast<double>(simulation.statistics().bins_over_cfl));
  }
  metrics["particle_updates_per_second"] =
      wall > 0 ? (simulation.numerics().time_bins.max_bins > 0 ? updates : static_cast<double>(particle_steps)) / wall : 0.0;
  metrics["energy_rel_drift"] = (after.total_energy() - before.total_energy()) / before.total_energy();
  metrics["momentum_rel_drift"] = (after.momentum - before.momentum).norm() / std::max(momentum_scale, 1e-300);
  metrics["mass_rel_drift"] = (after.mass - before.mass) / before.mass;
  metrics["config"] = context.config;
}

std::vector<double> binned_volume_mean(const Simulation& simulation, const std::function<double(std::size_t)>& coordinate,
                                       const std::function<double(std::size_t)>& value, double lo, double hi, int bins,
                                       std::vector<double>* volume_per_bin) {
  const auto& store = simulation.particles();
  std::vector<double> local(2 * static_cast<std::size_t>(bins), 0.0);
  const auto& m = store.get<field::Mass>();
  const auto& rho = store.get<field::Density>();
  for (std::size_t i = 0; i < store.n_owned(); ++i) {
    const double s = coordinate(i);
    if (s < lo || s >= hi) continue;
    const auto bin = static_cast<std::size_t>((s - lo) / (hi - lo) * bins);
    const double volume = m[i] / rho[i];
    local[2 * bin] += volume * value(i);
    local[2 * bin + 1] += volume;
  }
  const auto global = simulation.domain().sum(local);
  std::vector<double> mean(bins, std::nan(""));
  if (volume_per_bin) volume_per_bin->assign(bins, 0.0);
  for (int b = 0; b < bins; ++b) {
    if (global[2 * b + 1] > 0) mean[b] = global[2 * b] / global[2 * b + 1];
    if (volume_per_bin) (*volume_per_bin)[b] = global[2 * b + 1];
  }
  return mean;
}

}  // namespace verify
}  // namespace deflect::solver
