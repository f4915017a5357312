#pragma once
// `deflect solve RUN.json [--out DIR] [--restart]`: the run contract of ARCHITECTURE.md §3 as a library
// call, so the CLI and the campaign's in-process launcher run exactly the same code. The run folder
// layout, statuses and exit codes are documented in docs/run-contract.md.
#include <mpi.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <string>

namespace deflect::solver {

struct SolveRequest {
  std::string spec_path;               // the run spec (JSON)
  std::string out_dir;                 // run folder (required: an empty one is a ConfigError)
  bool restart = false;                // continue from the newest checkpoint in out_dir/checkpoint (if any)
  std::function<bool()> should_stop;   // polled after every step (any rank true stops all); may be empty
  bool progress = false;               // a progress line on stderr when rank 0's stderr is a terminal
};

enum class RunStatus { finished, stopped, failed };
const char* status_name(RunStatus status);

struct SolveResult {
  RunStatus status = RunStatus::failed;
  std::string reason;        // why it stopped or failed; "reached t_end" when finished
  nlohmann::json result;     // the content of result.json (same on every rank)
  std::string run_dir;
  /// The CLI's exit status: 0 finished or stopped, 3 failed (config errors throw before, exit 2).
  int exit_code() const { return status == RunStatus::failed ? 3 : 0; }
};

/// Runs (or continues) one run on `comm`; collective. A bad spec throws ConfigError before anything is
/// written. A simulation failure (non-finite state, dt collapse, step limit) is caught, checkpointed
/// where possible, and reported as status failed in result.json. Re-entrant: several calls may run one
/// after the other (or on disjoint communicators) in one process.
SolveResult solve(const SolveRequest& request, MPI_Comm comm);

/// The one global of the run layer: a flag set by SIGTERM (and SIGINT), for SolveRequest::should_stop.
void install_stop_signal_handlers();
bool stop_signal_received();
void clear_stop_signal();

/// SIGTERM/SIGINT that arrive before a command knows what it is (process start, MPI_Init, argument
/// parsing) are held, not acted on: `hold_stop_signals` blocks them in the calling thread (call it
/// first in main, so threads that MPI_Init starts inherit the mask), `release_stop_signals` unblocks
/// them. A command that stops gracefully (solve, campaign run) installs its handlers first, so a held
/// signal becomes its stop request; any other command releases them to their default action, and a
/// held signal then ends it as it would have without the hold.
void hold_stop_signals();
void release_stop_signals(bool install_handlers);

}  // namespace deflect::solver
