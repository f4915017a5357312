// The `deflect` executable: one binary, one subcommand per user task.
#include "deflect/campaign/cli.hpp"

#include <mpi.h>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int status = deflect::campaign::run_cli(argc, argv);
  MPI_Finalize();
  return status;
}
