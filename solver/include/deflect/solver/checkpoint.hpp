#pragma once
// Checkpoints: the full state of a run (every particle field with role::restart, the ClockState, the
// run loop's own counters and the resolved spec) in one HDF5 file written collectively as global arrays,
// so a run continues on any rank count. Written under a temporary name and renamed: whole or absent.
// Format: a deflect snapshot (docs/output.md) with format "deflect-snapshot" and a "config" attribute
// holding {"checkpoint": {"clock": ..., "loop": ..., "spec": ...}}; it opens in ParaView like a snapshot.
#include "deflect/solver/particles.hpp"
#include "deflect/solver/simulation.hpp"

#include <mpi.h>

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace deflect::solver {

struct CheckpointContent {
  ClockState clock;
  nlohmann::json loop = nlohmann::json::object();  // the run loop's counters (next history sample, ...)
  nlohmann::json spec = nlohmann::json::object();  // the resolved run spec
};

/// "<dir>/ckpt_<step, 10 digits>.h5".
std::string checkpoint_path(const std::string& dir, long step);

/// Writes the simulation's owned particles from every rank into one file in `dir` (created if needed),
/// then removes all but the newest `keep` checkpoints and stale temporaries. Collective; returns the path.
std::string write_checkpoint(const std::string& dir, const Simulation& simulation, const CheckpointContent& content,
                             int keep);

/// The newest complete checkpoint in `dir` (highest step), or nothing. Collective: rank 0 looks, every
/// rank gets its answer.
std::optional<std::string> newest_checkpoint(const std::string& dir, MPI_Comm comm);

struct LoadedCheckpoint {
  CheckpointContent content;
  ParticleStore particles;            // this rank's contiguous share of the rows (Simulation::resume rebalances)
  std::int64_t particle_count = 0;    // all ranks
  std::int64_t written_by_ranks = 0;  // the rank count that wrote it
};

/// Reads a checkpoint written on any number of ranks; rank r of P takes rows [r N / P, (r + 1) N / P).
/// Every field with role::restart must be present (std::runtime_error naming the file and field if not).
/// Collective.
LoadedCheckpoint read_checkpoint(const std::string& path, MPI_Comm comm);

}  // namespace deflect::solver
