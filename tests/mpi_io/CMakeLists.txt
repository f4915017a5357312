# The parallel-HDF5 path of write_snapshot, checked on 2 ranks (tests/io/ runs as a single rank).
# Included from tests/CMakeLists.txt with add_subdirectory(mpi_io).
add_executable(test_mpi_io_snapshot_two_ranks snapshot_two_ranks.cpp)
target_link_libraries(test_mpi_io_snapshot_two_ranks PRIVATE deflect::solver deflect_warnings)
add_test(NAME "io: snapshot on 2 ranks"
         COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe -np 2 $<TARGET_FILE:test_mpi_io_snapshot_two_ranks>)
set_tests_properties("io: snapshot on 2 ranks" PROPERTIES
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"
                     TIMEOUT 120)
