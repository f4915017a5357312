#pragma once
// What one run will write before it runs: its particle count (the problem's set-up is built, on this
// process alone) and the size of one snapshot, measured by writing the initial particles as a snapshot
// the way the run loop does. `deflect campaign new` prints the disk cost per run from it.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace deflect::solver {

struct RunEstimate {
  std::int64_t particles = 0;       // [1] particles of the set-up (target + impactor)
  std::int64_t snapshot_bytes = 0;  // [B] one snapshot as written: the .h5 and its .xdmf
  long snapshots = 0;               // [1] snapshots the run writes (controls.snapshot_interval_s, t_end_s)
  double t_end_s = 0.0;             // [s]
  double snapshot_interval_s = 0.0; // [s] 0: no snapshots
  [[nodiscard]] std::int64_t snapshot_bytes_total() const { return snapshot_bytes * snapshots; }

  // Measured throughput (benchmark_steps > 0): the first steps of the run itself, on this process.
  int benchmark_steps = 0;          // [1] steps timed
  int benchmark_threads = 1;        // [1] OpenMP threads they ran on
  double benchmark_wall_s = 0.0;    // [s] their wall time
  double benchmark_dt_s = 0.0;      // [s] their mean time step
  /// [1] steps to t_end at the measured mean step (the early steps, with the impactor still fast,
  /// are among the shortest of an impact run, so this tends to overestimate).
  [[nodiscard]] double steps() const { return benchmark_dt_s > 0.0 ? t_end_s / benchmark_dt_s : 0.0; }
  /// [core s] one run's cost: steps() × the measured core-seconds per step (cost taken as
  /// proportional to cores, i.e. perfect parallel scaling).
  [[nodiscard]] double core_seconds() const {
    return benchmark_steps > 0 ? steps() * benchmark_wall_s * benchmark_threads / benchmark_steps : 0.0;
  }
};

/// Snapshots written by a run that ends at t_end with the given interval: index k at the first step
/// end with t >= k·interval for k·interval <= t_end, the initial state (k = 0) included, and a
/// closing one at t_end when t_end is not itself a multiple of the interval. 0 when interval <= 0.
long snapshot_count(double t_end_s, double snapshot_interval_s);

/// Builds the problem of a run spec document (MPI_COMM_SELF; collective-free), writes one snapshot
/// of its initial particles into scratch_dir (removed again) and returns the counts; with
/// benchmark_steps > 0 it also runs that many steps of the simulation (on the threads of
/// solver::max_threads()) and times them. Throws ConfigError for a bad spec, std::runtime_error when
/// the scratch folder cannot be written or the simulation fails.
RunEstimate estimate_run(const nlohmann::json& document, const std::string& path, const std::string& base_dir,
                         const std::string& scratch_dir, int benchmark_steps = 0);

}  // namespace deflect::solver
