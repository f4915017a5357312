// The `deflect` executable: one binary, one subcommand per user task.
#include "deflect/campaign/cli.hpp"
#include "deflect/solver/run.hpp"

#include <mpi.h>

int main(int argc, char** argv) {
  // Held until the command is known (solver/run.hpp): a SIGTERM during start-up is then a stop request.
  deflect::solver::hold_stop_signals();
  MPI_Init(&argc, &argv);
  const int status = deflect::campaign::run_cli(argc, argv);
  MPI_Finalize();
  return status;
}
