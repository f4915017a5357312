// Catch2 entry point shared by every test executable. MPI is initialised once so that
// solver tests can build communicators; each test executable runs as a single rank.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <mpi.h>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int result = Catch::Session().run(argc, argv);
  MPI_Finalize();
  return result;
}
