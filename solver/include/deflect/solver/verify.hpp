#pragma once
// `deflect verify <problem>`: the analytic problems of the verification ladder (PHYSICS.md §7),
// each returning its error norms as JSON with keys named for what they measure.
#include <mpi.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace deflect::solver {

struct VerifyOptions {
  int resolution = 0;        // particles per unit length (problem-specific meaning); 0 = the config's
  std::string config_path;   // optional JSON overriding the problem's defaults
  std::string output_dir;    // optional: write initial and final snapshots there
  bool progress = false;     // print a progress line to stderr (rank 0)
};

std::vector<std::string> verification_problems();

/// Runs one problem on `comm` (any rank count) and returns its metrics (identical on every rank).
/// Throws ConfigError for bad input before any work, SimulationError if the run breaks down.
nlohmann::json run_verification(const std::string& problem, const VerifyOptions& options, MPI_Comm comm);

}  // namespace deflect::solver
