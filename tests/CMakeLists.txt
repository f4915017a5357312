# One Catch2 executable per library folder under tests/<lib>/; every TEST_CASE becomes a CTest test.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(deflect_catch_main STATIC catch_main.cpp)
target_link_libraries(deflect_catch_main PUBLIC Catch2::Catch2 MPI::MPI_C)

set(DEFLECT_SOURCE_DIR ${CMAKE_SOURCE_DIR})

function(deflect_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target test_${folder})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE deflect_catch_main ${ARGN} deflect_warnings)
  target_compile_definitions(${target} PRIVATE
    DEFLECT_SOURCE_DIR="${DEFLECT_SOURCE_DIR}"
    DEFLECT_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
    DEFLECT_BINARY="$<TARGET_FILE:deflect>")
  catch_discover_tests(${target} TEST_PREFIX "${folder}: "
                       PROPERTIES ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
endfunction()

deflect_add_test_folder(solver deflect::solver)
deflect_add_test_folder(io deflect::solver)
deflect_add_test_folder(sampling deflect::sampling)
deflect_add_test_folder(surrogate deflect::surrogate)
deflect_add_test_folder(extrapolate deflect::extrapolate)
deflect_add_test_folder(db deflect::db)
deflect_add_test_folder(campaign deflect::campaign)
# Solid mechanics (issue 4), impact set-up and diagnostics, the run contract (`deflect solve`).
deflect_add_test_folder(materials deflect::solver)
deflect_add_test_folder(solid deflect::solver)
deflect_add_test_folder(impact deflect::solver)
deflect_add_test_folder(run deflect::solver)
# Folders whose tests start the `deflect` executable.
foreach(folder solver solid run campaign)
  if(TARGET test_${folder})
    add_dependencies(test_${folder} deflect)
  endif()
endforeach()

# Cross-process checks: serial vs. mpirun -np 2 (tests/mpi), parallel HDF5 (tests/mpi_io).
include(${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_tests.cmake)
add_subdirectory(mpi_io)
