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

# Campaign tests: a model solver (TEST DOUBLE of `deflect solve` with an analytic dV(t)), linked into
# test_campaign for the in-process launcher and built as an executable for the local launcher and the
# kill -9 fault tests.
if(TARGET test_campaign)
  add_library(deflect_model_solver STATIC campaign/model_solver/model_solver.cpp)
  target_include_directories(deflect_model_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/campaign/model_solver)
  target_link_libraries(deflect_model_solver PUBLIC deflect::solver nlohmann_json::nlohmann_json PRIVATE deflect_warnings)
  add_executable(deflect_model_solver_cli campaign/model_solver/main.cpp)
  set_target_properties(deflect_model_solver_cli PROPERTIES OUTPUT_NAME deflect-model-solver)
  target_link_libraries(deflect_model_solver_cli PRIVATE deflect_model_solver deflect_warnings)
  target_link_libraries(test_campaign PRIVATE deflect_model_solver)
  add_dependencies(test_campaign deflect_model_solver_cli)
  target_compile_definitions(test_campaign PRIVATE DEFLECT_MODEL_SOLVER="$<TARGET_FILE:deflect_model_solver_cli>")
endif()

# Cross-process checks: serial vs. mpirun -np 2 (tests/mpi), parallel HDF5 (tests/mpi_io).
include(${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_tests.cmake)
add_subdirectory(mpi_io)

# Fuzz targets: their corpora replayed as tests (scripts/fuzz.sh runs them under libFuzzer).
add_subdirectory(fuzz)

# A real viewer: a short impact run's XDMF opened with ParaView's default reader under xvfb-run
# (tests/viewer/paraview_test.sh); SKIP (exit 77) only where pvbatch is not installed.
add_test(NAME "viewer: ParaView opens a run's snapshot (default XDMF3 reader, counts, ranges, image)"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/viewer/paraview_test.sh $<TARGET_FILE:deflect> ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/viewer-paraview)
set_tests_properties("viewer: ParaView opens a run's snapshot (default XDMF3 reader, counts, ranges, image)" PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 600
                     ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
