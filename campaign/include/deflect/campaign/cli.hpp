#pragma once
// Entry point of the `deflect` command line (subcommands: verify, ...).
namespace deflect::campaign {
/// Parses the arguments and runs the chosen subcommand; returns the process exit status.
/// MPI is initialised by the caller.
int run_cli(int argc, char** argv);
}  // namespace deflect::campaign
