#pragma once
// Internal to the run layer: what `deflect solve` needs from a problem (its set-up, materials and
// diagnostics), so the run loop, checkpoints and the run folder are written once for every problem.
#include "deflect/solver/output.hpp"
#include "deflect/solver/run_spec.hpp"
#include "deflect/solver/simulation.hpp"

#include <mpi.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace deflect::solver::run {

class RunProblem {
 public:
  virtual ~RunProblem() = default;
  /// Names the problem in file metadata ("impact", "sphere_collision").
  virtual std::string name() const = 0;
  /// Fresh materials for a Simulation (it takes ownership, so each call builds new ones).
  virtual std::vector<Material> materials() const = 0;
  virtual BoundaryBox box() const { return {}; }
  /// This rank's share of the initial particles; global ids do not depend on the rank count.
  virtual ParticleStore initial_particles() const = 0;
  /// History columns after "time [s]" (the loop appends step, dt and wall time).
  virtual std::vector<output::HistoryWriter::Column> columns() const = 0;
  /// One history row for the columns above. Collective over the simulation's communicator.
  virtual std::vector<double> sample(const Simulation& simulation) const = 0;
  /// The result.json metrics (keys of docs/run-contract.md; null where not computable). Collective.
  virtual nlohmann::json final_metrics(const Simulation& simulation) const = 0;
  /// Simulated times at which measure() is recorded into result.json's "measurements" (e.g. craters).
  virtual std::vector<double> measurement_times_s() const { return {}; }
  /// One measurement of the current state. Collective.
  virtual nlohmann::json measure(const Simulation&) const { return nlohmann::json::object(); }
  /// Integer fields a snapshot carries besides the particle store's (the impact's "ejecta" flag), one
  /// value per owned particle of `store`. Collective-free.
  virtual std::vector<std::pair<std::string, std::vector<std::int64_t>>> snapshot_int_fields(
      const ParticleStore& /*store*/) const {
    return {};
  }
  /// What the set-up built (particle counts, masses), for result.json's "setup". Collective-free.
  virtual nlohmann::json setup_summary() const { return nlohmann::json::object(); }
};

/// Reads the spec's "problem", "impactor" and "target" sections (refusing unknown keys there) and builds
/// the problem for `comm`. "problem"/"type" picks the kind: "impact" (default) or "sphere_collision"
/// (a small test problem for the run machinery). Throws ConfigError.
std::unique_ptr<RunProblem> make_run_problem(const RunSpec& spec, MPI_Comm comm);

std::unique_ptr<RunProblem> make_sphere_collision(const RunSpec& spec, MPI_Comm comm);
std::unique_ptr<RunProblem> make_impact_problem(const RunSpec& spec, MPI_Comm comm);
/// A sphere fired into a box plate on one cubic lattice (LAMMPS MACHDYN impact3d; problem_plate.cpp).
std::unique_ptr<RunProblem> make_sphere_plate(const RunSpec& spec, MPI_Comm comm);

/// A material from the run spec's material JSON (contract: name, eos, strength, damage, porosity).
Material material_from_spec(ConfigSection section, const RunSpec& spec);

}  // namespace deflect::solver::run
