# deflect::solver — the embedded SPH impact solver. A leaf library: it includes no other deflect library.
file(GLOB_RECURSE DEFLECT_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(deflect_solver ${DEFLECT_SOLVER_SOURCES})
add_library(deflect::solver ALIAS deflect_solver)
target_include_directories(deflect_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(deflect_solver SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(deflect_solver
  PUBLIC MPI::MPI_C OpenMP::OpenMP_CXX Eigen3::Eigen nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES} ${HDF5_LIBRARIES}
  PRIVATE tinyobjloader::tinyobjloader deflect_version deflect_warnings)
target_compile_definitions(deflect_solver PUBLIC ${HDF5_DEFINITIONS} ${HDF5_C_DEFINITIONS})
# The batch solid pair kernel is compiled for SSE2, AVX2 and AVX-512 in one unit and picked at run time;
# its lanes must round exactly as the scalar reference does (no fused multiply-add); sqrt must not carry
# errno's branch, and floating-point exceptions are not trapped, so that GCC may evaluate both arms of
# the kernel's selects: either would keep the loop scalar (src/solid/solid_pair_batch.cpp). None of the
# three changes a computed value.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/solid/solid_pair_batch.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/src/pair/gas_pair_batch.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/src/neighbour_candidates.cpp
                            PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-fno-trapping-math")
