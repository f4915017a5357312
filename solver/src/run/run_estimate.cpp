// estimate_run: the particle count and the measured size of one snapshot of a run, before it runs.
#include "deflect/solver/run_estimate.hpp"

#include "deflect/solver/output.hpp"
#include "deflect/solver/parallel.hpp"
#include "deflect/solver/run_spec.hpp"
#include "deflect/solver/simulation.hpp"
#include "deflect/version.hpp"
#include "run/field_columns.hpp"
#include "run/run_problem.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <unistd.h>

namespace deflect::solver {

namespace fs = std::filesystem;

long snapshot_count(double t_end_s, double snapshot_interval_s) {
  if (!(snapshot_interval_s > 0.0) || !(t_end_s >= 0.0)) return 0;
  // The run loop's own rounding (solve.cpp: due at t >= k·interval·(1 − 1e-12)).
  const double ratio = t_end_s / snapshot_interval_s;
  const auto whole = static_cast<long>(std::floor(ratio * (1.0 + 1e-12)));
  const bool closing_extra = ratio - static_cast<double>(whole) > 1e-9;
  return whole + 1 + (closing_extra ? 1 : 0);
}

RunEstimate estimate_run(const nlohmann::json& document, const std::string& path, const std::string& base_dir,
                         const std::string& scratch_dir, int benchmark_steps) {
  const RunSpec spec = run_spec_from_json(document, path, base_dir);
  const auto problem = run::make_run_problem(spec, MPI_COMM_SELF);
  const ParticleStore particles = problem->initial_particles();

  RunEstimate estimate;
  estimate.particles = static_cast<std::int64_t>(particles.n_owned());
  estimate.t_end_s = spec.controls.t_end_s;
  estimate.snapshot_interval_s = spec.controls.snapshot_interval_s;
  estimate.snapshots = snapshot_count(spec.controls.t_end_s, spec.controls.snapshot_interval_s);

  // Written exactly as solve.cpp writes a snapshot, so the size includes HDF5's and the metadata's share.
  const auto flat = run::flatten_fields(particles, role::output);
  const auto extra = problem->snapshot_int_fields(particles);
  auto int_views = flat.int_views();
  for (const auto& [name, values] : extra) int_views.push_back({name, values});
  fs::create_directories(scratch_dir);
  const fs::path h5 = fs::path(scratch_dir) / ("estimate_" + std::to_string(::getpid()) + ".h5");
  const output::RunMetadata metadata{spec.resolved(), version_string, git_revision, problem->name()};
  output::write_snapshot(h5.string(), MPI_COMM_SELF, 0.0, 0,
                         std::span<const std::int64_t>(particles.get<field::GlobalId>().data(), particles.n_owned()),
                         flat.views(), int_views, metadata);
  const fs::path xdmf = output::xdmf_path_for(h5.string());
  estimate.snapshot_bytes = static_cast<std::int64_t>(fs::file_size(h5) + fs::file_size(xdmf));
  std::error_code ignored;
  fs::remove(h5, ignored);
  fs::remove(xdmf, ignored);

  if (benchmark_steps > 0) {
    Simulation simulation(MPI_COMM_SELF, problem->box(), spec.numerics, problem->materials(), particles);
    simulation.initialise();  // not timed: partition, flaws, first derivatives (once per run)
    const auto start = std::chrono::steady_clock::now();
    while (simulation.step_count() < benchmark_steps && simulation.time() < spec.controls.t_end_s) simulation.step();
    estimate.benchmark_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    estimate.benchmark_steps = static_cast<int>(simulation.step_count());
    estimate.benchmark_threads = max_threads();
    if (estimate.benchmark_steps > 0) estimate.benchmark_dt_s = simulation.time() / static_cast<double>(estimate.benchmark_steps);
  }
  return estimate;
}

}  // namespace deflect::solver
