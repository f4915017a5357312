#pragma once
// The run spec of `deflect solve` (docs/run-contract.md): one JSON file with the sections "problem",
// "impactor", "target", "numerics" and "controls". This header reads the parts the run loop itself
// owns (controls, numerics) and keeps the rest as JSON for the problem set-up, which reads its own
// sections with ConfigSection and refuses unknown keys there.
#include "deflect/solver/config.hpp"
#include "deflect/solver/simulation.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>

namespace deflect::solver {

/// How the run loop samples, checkpoints and stops. Every time is simulated time unless named wall.
struct RunControls {
  double t_end_s = 0.0;                   // [s] simulated end time (required)
  double history_interval_s = 0.0;        // [s] a history row at the first step end after each k * interval
  long checkpoint_interval_steps = 0;     // [1] checkpoint every N steps (0: only by wall clock / at the end)
  double checkpoint_interval_wall_s = 600.0;  // [s] wall-clock seconds between checkpoints (0: off)
  int keep_checkpoints = 2;               // [1] newest checkpoints kept on disk
  double snapshot_interval_s = 0.0;       // [s] field snapshots (HDF5 + XDMF); 0: none
  long max_steps = 0;                     // [1] stop as failed after this many steps (0: no limit)
  std::uint64_t seed = 1;                 // [1] global seed (flaws are drawn from hash(seed, particle id))
  bool final_checkpoint = true;           // a checkpoint at t_end, so a later run can extend t_end_s
};

RunControls controls_from_json(ConfigSection section);
nlohmann::json to_json(const RunControls& controls);

struct RunSpec {
  std::string path;          // the spec file (errors name it; relative paths inside resolve from its folder)
  std::string base_dir;      // folder of the spec file
  nlohmann::json document;   // the file as read (ignored top-level keys kept, so run.json keeps them too)
  RunControls controls;
  NumericsConfig numerics;
  /// The spec as written to run.json: the document with "numerics" and "controls" completed with
  /// their defaults.
  nlohmann::json resolved() const;
};

/// Reads and checks a spec file. Top-level keys "campaign", "truth", "description" and any key
/// starting with '_' are ignored; any other unknown top-level key is a ConfigError.
RunSpec load_run_spec(const std::string& path);
/// The same from a parsed document (`path` names it in errors; `base_dir` resolves relative files).
RunSpec run_spec_from_json(const nlohmann::json& document, const std::string& path, const std::string& base_dir);

/// The checks of a spec that build nothing: run_spec_from_json, then the material reader on
/// /target/material and /impactor/material (where they are objects). A campaign's `campaign new`
/// runs it on its template with each axis at both ends, so a binding to a key no reader knows, or an
/// axis range a material refuses, is found before any run. Throws ConfigError.
void check_run_spec_without_setup(const nlohmann::json& document, const std::string& path, const std::string& base_dir);

/// The first JSON pointer at which a resolved spec differs from the spec stored in a checkpoint in
/// the sections a restart must keep (problem, impactor, target, numerics); "" when it may continue.
/// The stored numerics are resolved again with today's defaults first, so a numerics key added
/// after the checkpoint was written (its default then) does not refuse the restart.
std::string restart_spec_difference(const nlohmann::json& checkpoint_spec, const nlohmann::json& resolved,
                                    const std::string& checkpoint);

}  // namespace deflect::solver
